// The connection front (connection_server.hpp): the HeadWaiter's epoll loop, the on-demand
// worker pool and the bounded socket stream around httplib's request parser.
#include "http/connection_server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string_view>

namespace cdnc::server {

namespace {

using SteadyClock = std::chrono::steady_clock;

const char* reason_phrase(int status) {
  switch (status) {
    case 408: return "Request Timeout";
    case 414: return "URI Too Long";
    case 431: return "Request Header Fields Too Large";
    default: return "Error";
  }
}

//! poll() for `events` up to `timeout` (0 = just look); true when ready.
bool wait_for(int socket, short events, milliseconds timeout) {
  pollfd pfd{socket, events, 0};
  const auto deadline = SteadyClock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<milliseconds>(deadline - SteadyClock::now());
    const int rc = ::poll(&pfd, 1, static_cast<int>(std::max<long long>(0, left.count())));
    if (rc > 0) return true;
    if (rc == 0) return false;
    if (errno != EINTR) return false;
  }
}

void close_socket(int socket) {
  ::shutdown(socket, SHUT_RDWR);
  ::close(socket);
}

//! The httplib::Stream a worker serves a request through. The head, which the HeadWaiter saw
//! complete in the socket buffer, is read in one go; nothing past the request is ever read,
//! so the connection's next request stays in the socket for the HeadWaiter.
class ConnectionStream : public httplib::Stream {
 public:
  ConnectionStream(int socket, const ConnectionLimits& limits)
      : socket_(socket), limits_(limits),
        body_deadline_(SteadyClock::now() + limits.body_timeout) {}

  //! Reads exactly the head's bytes (already buffered); false if the connection broke.
  bool load_head(std::size_t head_bytes) {
    head_.resize(head_bytes);
    std::size_t got = 0;
    while (got < head_bytes) {
      const ssize_t n = ::recv(socket_, head_.data() + got, head_bytes - got, MSG_DONTWAIT);
      if (n > 0) {
        got += static_cast<std::size_t>(n);
      } else if (n < 0 && errno == EINTR) {
        continue;
      } else {
        return false;
      }
    }
    return true;
  }

  bool is_readable() const override {
    if (head_offset_ < head_.size()) return true;
    const auto left =
        std::chrono::duration_cast<milliseconds>(body_deadline_ - SteadyClock::now());
    if (left.count() <= 0) return false;
    return wait_for(socket_, POLLIN, std::min(limits_.read_timeout, left));
  }

  bool is_writable() const override {
    if (!wait_for(socket_, POLLOUT, limits_.write_timeout)) return false;
    // Alive unless the peer has closed: readable with nothing to read means EOF.
    if (!wait_for(socket_, POLLIN, milliseconds(0))) return true;
    char byte;
    const ssize_t n = ::recv(socket_, &byte, 1, MSG_PEEK | MSG_DONTWAIT);
    return n > 0 || (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR));
  }

  ssize_t read(char* ptr, size_t size) override {
    if (head_offset_ < head_.size()) {
      const std::size_t n = std::min(size, head_.size() - head_offset_);
      std::memcpy(ptr, head_.data() + head_offset_, n);
      head_offset_ += n;
      return static_cast<ssize_t>(n);
    }
    for (;;) {
      if (!is_readable()) return -1;
      const ssize_t n = ::recv(socket_, ptr, size, MSG_DONTWAIT);
      if (n >= 0) return n;
      if (errno != EINTR && errno != EAGAIN && errno != EWOULDBLOCK) return -1;
    }
  }

  //! Waits at most the write timeout for room, then writes what fits. httplib calls this
  //! until everything is written, so a peer that reads nothing fails it after the timeout.
  ssize_t write(const char* ptr, size_t size) override {
    for (;;) {
      if (!wait_for(socket_, POLLOUT, limits_.write_timeout)) return -1;
      const ssize_t n = ::send(socket_, ptr, size, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n >= 0) return n;
      if (errno != EINTR && errno != EAGAIN && errno != EWOULDBLOCK) return -1;
    }
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    address(::getpeername, ip, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    address(::getsockname, ip, port);
  }
  socket_t socket() const override { return socket_; }

 private:
  template <class Query>
  void address(Query query, std::string& ip, int& port) const {
    sockaddr_storage addr{};
    socklen_t length = sizeof addr;
    if (query(socket_, reinterpret_cast<sockaddr*>(&addr), &length) != 0) return;
    char text[INET6_ADDRSTRLEN] = {};
    if (addr.ss_family == AF_INET) {
      const auto* in = reinterpret_cast<const sockaddr_in*>(&addr);
      ::inet_ntop(AF_INET, &in->sin_addr, text, sizeof text);
      port = ntohs(in->sin_port);
    } else if (addr.ss_family == AF_INET6) {
      const auto* in6 = reinterpret_cast<const sockaddr_in6*>(&addr);
      ::inet_ntop(AF_INET6, &in6->sin6_addr, text, sizeof text);
      port = ntohs(in6->sin6_port);
    }
    ip = text;
  }

  const int socket_;
  const ConnectionLimits& limits_;
  const SteadyTime body_deadline_;
  std::string head_;
  std::size_t head_offset_ = 0;
};

//! A request from a string, the response into a string: for prime_library().
class MemoryStream : public httplib::Stream {
 public:
  explicit MemoryStream(std::string request) : request_(std::move(request)) {}
  bool is_readable() const override { return true; }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, size_t size) override {
    const std::size_t n = std::min(size, request_.size() - offset_);
    std::memcpy(ptr, request_.data() + offset_, n);
    offset_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    response_.append(ptr, size);
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { ip = "127.0.0.1", port = 0; }
  void get_local_ip_and_port(std::string& ip, int& port) const override { ip = "127.0.0.1", port = 0; }
  socket_t socket() const override { return INVALID_SOCKET; }
  const std::string& response() const { return response_; }

 private:
  std::string request_;
  std::size_t offset_ = 0;
  std::string response_;
};

//! httplib's accept loop hands each socket to its task queue; registering it with the
//! HeadWaiter is quick and never blocks, so it runs right there on the accept thread.
class InlineTaskQueue : public httplib::TaskQueue {
 public:
  void enqueue(std::function<void()> fn) override { fn(); }
  void shutdown() override {}
};

}  // namespace

// ---- WorkerPool ---------------------------------------------------------------------------

WorkerPool::WorkerPool(std::size_t max_threads, std::size_t kept_threads, milliseconds retire_after)
    : max_threads_(std::max<std::size_t>(1, max_threads)),
      kept_threads_(kept_threads),
      retire_after_(retire_after) {}

WorkerPool::~WorkerPool() { shutdown(); }

bool WorkerPool::submit(std::function<void()> job) {
  std::unique_lock lock(mutex_);
  if (stopped_) return false;
  jobs_.push_back(std::move(job));
  if (idle_ < jobs_.size() && threads_.size() - retired_.size() < max_threads_) {
    join_retired_locked();
    std::thread thread([this] { work(); });
    const auto id = thread.get_id();
    threads_.emplace(id, std::move(thread));
  }
  lock.unlock();
  wake_.notify_one();
  return true;
}

void WorkerPool::join_retired_locked() {
  for (const auto id : retired_) {
    auto it = threads_.find(id);
    if (it == threads_.end()) continue;
    it->second.join();  // it has left work(); only its return remains
    threads_.erase(it);
  }
  retired_.clear();
}

void WorkerPool::work() {
  std::unique_lock lock(mutex_);
  for (;;) {
    ++idle_;
    const bool woken = wake_.wait_for(lock, retire_after_, [&] { return stopped_ || !jobs_.empty(); });
    --idle_;
    if (!jobs_.empty()) {
      auto job = std::move(jobs_.front());
      jobs_.pop_front();
      lock.unlock();
      try {
        job();
      } catch (const std::exception& e) {
        spdlog::error("connection worker: {}", e.what());
      } catch (...) {
        spdlog::error("connection worker: unknown exception");
      }
      job = nullptr;
      lock.lock();
      continue;
    }
    if (stopped_) return;
    const std::size_t live = threads_.size() - retired_.size();
    if (!woken && live > kept_threads_) {
      retired_.push_back(std::this_thread::get_id());
      return;
    }
  }
}

void WorkerPool::shutdown() {
  std::map<std::thread::id, std::thread> threads;
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
  }
  wake_.notify_all();
  // Joined without the lock: the last jobs may still submit (and be refused) or finish.
  for (;;) {
    {
      std::lock_guard lock(mutex_);
      if (threads_.empty()) break;
      threads.swap(threads_);
      retired_.clear();
    }
    for (auto& [id, thread] : threads) thread.join();
    threads.clear();
  }
}

std::size_t WorkerPool::threads() const {
  std::lock_guard lock(mutex_);
  return threads_.size() - retired_.size();
}

std::size_t WorkerPool::busy() const {
  std::lock_guard lock(mutex_);
  return threads_.size() - retired_.size() - idle_;
}

// ---- HeadWaiter ---------------------------------------------------------------------------

HeadWaiter::HeadWaiter(const ConnectionLimits& limits, Ready ready)
    : limits_(limits), ready_(std::move(ready)),
      peek_(limits.max_request_line + limits.max_header_bytes + 8) {
  epoll_ = ::epoll_create1(EPOLL_CLOEXEC);
  wake_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (epoll_ < 0 || wake_ < 0) throw std::runtime_error(std::string("epoll: ") + std::strerror(errno));
  epoll_event event{};
  event.events = EPOLLIN;
  event.data.fd = wake_;
  ::epoll_ctl(epoll_, EPOLL_CTL_ADD, wake_, &event);
  thread_ = std::thread([this] { loop(); });
}

HeadWaiter::~HeadWaiter() {
  stop();
  ::close(epoll_);
  ::close(wake_);
}

bool HeadWaiter::add(int socket, milliseconds timeout, int served) {
  std::lock_guard lock(mutex_);
  if (stopped_) {
    close_socket(socket);
    return false;
  }
  if (const auto stale = entries_.find(socket); stale != entries_.end()) {
    deadlines_.erase({stale->second.deadline, socket});
  }
  Entry& entry = entries_[socket];
  entry = Entry{};
  entry.served = served;
  set_deadline_locked(socket, entry, SteadyClock::now() + timeout);
  epoll_event event{};
  // Edge-triggered: a peek leaves the bytes in place, so level-triggered would fire again at
  // once; each new segment is a new edge. Adding a socket with bytes waiting reports it too.
  event.events = EPOLLIN | EPOLLRDHUP | EPOLLET;
  event.data.fd = socket;
  if (::epoll_ctl(epoll_, EPOLL_CTL_ADD, socket, &event) != 0) {
    close_locked(socket);
    return false;
  }
  return true;
}

void HeadWaiter::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopped_) return;
    stopped_ = true;
  }
  const std::uint64_t one = 1;
  [[maybe_unused]] const auto n = ::write(wake_, &one, sizeof one);
  if (thread_.joinable()) thread_.join();
  std::lock_guard lock(mutex_);
  while (!entries_.empty()) close_locked(entries_.begin()->first);
}

std::size_t HeadWaiter::size() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

void HeadWaiter::set_deadline_locked(int socket, Entry& entry, SteadyTime deadline) {
  deadlines_.erase({entry.deadline, socket});
  entry.deadline = deadline;
  deadlines_.insert({deadline, socket});
}

void HeadWaiter::close_locked(int socket) {
  auto it = entries_.find(socket);
  if (it == entries_.end()) return;
  deadlines_.erase({it->second.deadline, socket});
  entries_.erase(it);
  ::epoll_ctl(epoll_, EPOLL_CTL_DEL, socket, nullptr);
  close_socket(socket);
}

void HeadWaiter::loop() {
  std::vector<epoll_event> events(kEpollBatch);
  for (;;) {
    int timeout_ms = static_cast<int>(kWaiterTick.count());
    {
      std::lock_guard lock(mutex_);
      if (stopped_) return;
      if (!deadlines_.empty()) {
        const auto left = std::chrono::duration_cast<milliseconds>(deadlines_.begin()->first -
                                                                   SteadyClock::now());
        timeout_ms = static_cast<int>(std::clamp<long long>(left.count() + 1, 0, kWaiterTick.count()));
      }
    }
    const int n = ::epoll_wait(epoll_, events.data(), static_cast<int>(events.size()), timeout_ms);
    if (n < 0 && errno != EINTR) {
      spdlog::error("epoll_wait: {}", std::strerror(errno));
      return;
    }
    for (int i = 0; i < n; ++i) {
      const int socket = events[static_cast<std::size_t>(i)].data.fd;
      if (socket == wake_) continue;
      on_readable(socket);
    }
    // Deadlines that have passed.
    for (;;) {
      int socket = -1;
      {
        std::lock_guard lock(mutex_);
        if (stopped_) return;
        if (deadlines_.empty() || deadlines_.begin()->first > SteadyClock::now()) break;
        socket = deadlines_.begin()->second;
        const auto entry = entries_.find(socket);
        if (entry == entries_.end() || entry->second.deadline != deadlines_.begin()->first) {
          // A stale deadline: never expected, and it must not spin the loop.
          deadlines_.erase(deadlines_.begin());
          continue;
        }
      }
      on_deadline(socket);
    }
  }
}

void HeadWaiter::on_readable(int socket) {
  std::unique_lock lock(mutex_);
  auto it = entries_.find(socket);
  if (it == entries_.end()) return;
  Entry& entry = it->second;

  if (entry.lingering) {  // discard until the peer closes
    char discard[4096];
    for (;;) {
      const ssize_t n = ::recv(socket, discard, sizeof discard, MSG_DONTWAIT);
      if (n > 0) continue;
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
      close_locked(socket);
      return;
    }
  }

  const ssize_t n = ::recv(socket, peek_.data(), peek_.size(), MSG_PEEK | MSG_DONTWAIT);
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;
  if (n <= 0) {  // closed by the peer, or broken
    close_locked(socket);
    return;
  }
  entry.got_bytes = true;
  const std::string_view bytes(peek_.data(), static_cast<std::size_t>(n));
  const std::size_t line_end = bytes.find("\r\n");
  const std::size_t line_length = line_end == std::string_view::npos ? bytes.size() : line_end;
  if (line_length > limits_.max_request_line) {
    reply_and_linger_locked(socket, entry, 414,
                            "the request line is longer than " +
                                std::to_string(limits_.max_request_line) + " bytes");
    return;
  }
  const std::size_t head_end = bytes.find("\r\n\r\n");
  const std::size_t header_bytes =
      (head_end == std::string_view::npos ? bytes.size() : head_end + 2) -
      std::min(bytes.size(), line_length + 2);
  if (header_bytes > limits_.max_header_bytes) {
    reply_and_linger_locked(socket, entry, 431,
                            "the request's header fields exceed " +
                                std::to_string(limits_.max_header_bytes) + " bytes");
    return;
  }
  if (head_end == std::string_view::npos) return;  // wait for the rest of the head

  const int served = entry.served;
  deadlines_.erase({entry.deadline, socket});
  entries_.erase(it);
  ::epoll_ctl(epoll_, EPOLL_CTL_DEL, socket, nullptr);
  lock.unlock();
  ready_(socket, head_end + 4, served);
}

void HeadWaiter::on_deadline(int socket) {
  std::lock_guard lock(mutex_);
  auto it = entries_.find(socket);
  if (it == entries_.end()) return;
  Entry& entry = it->second;
  if (entry.got_bytes && !entry.lingering) {
    reply_and_linger_locked(socket, entry, 408,
                            "the request was not complete within " +
                                std::to_string(limits_.read_timeout.count()) + " ms");
  } else {
    close_locked(socket);  // idle, or done lingering
  }
}

void HeadWaiter::reply_and_linger_locked(int socket, Entry& entry, int status,
                                         const std::string& message) {
  // The message is built here from numbers only: always valid JSON.
  const std::string body = R"({"error":")" + message + R"(","field":null})";
  const std::string response = "HTTP/1.1 " + std::to_string(status) + " " + reason_phrase(status) +
                               "\r\nContent-Type: application/json\r\nContent-Length: " +
                               std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body;
  // A short answer fits the empty send buffer of a connection that has had no response yet.
  [[maybe_unused]] const ssize_t sent =
      ::send(socket, response.data(), response.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  ::shutdown(socket, SHUT_WR);
  spdlog::info("- (connection) {} {}", status, message);
  entry.lingering = true;
  set_deadline_locked(socket, entry, SteadyClock::now() + kLinger);
  // Discard what is already there; the rest arrives as new edges.
  char discard[4096];
  while (::recv(socket, discard, sizeof discard, MSG_DONTWAIT) > 0) {
  }
}

// ---- ConnectionServer ---------------------------------------------------------------------

ConnectionServer::ConnectionServer(const ConnectionLimits& limits)
    : limits_(limits),
      workers_(limits.max_threads, limits.kept_threads, limits.retire_after),
      waiter_(limits_, [this](int socket, std::size_t head_bytes, int served) {
        if (!workers_.submit([this, socket, head_bytes, served] { serve(socket, head_bytes, served); })) {
          close_socket(socket);
        }
      }) {
  new_task_queue = [] { return new InlineTaskQueue; };
  // httplib sets these as SO_RCVTIMEO / SO_SNDTIMEO on each accepted socket; the streams
  // here wait with poll() for the same times.
  const auto seconds = [](milliseconds ms) { return static_cast<time_t>(std::max<long long>(1, ms.count() / 1000)); };
  set_read_timeout(seconds(limits.read_timeout));
  set_write_timeout(seconds(limits.write_timeout));
  prime_library();
}

void ConnectionServer::prime_library() {
  // The chunked writer stops at once while svr_sock_ is invalid (not bound, or stopped): look
  // bound for the moment. No other thread exists yet, and nothing uses the value as a socket.
  svr_sock_ = 0;
  set_pre_routing_handler([](const httplib::Request&, httplib::Response& res) {
    res.set_chunked_content_provider("text/plain", [](std::size_t, httplib::DataSink& sink) {
      sink.write("x", 1);
      sink.done();
      return true;
    });
    return HandlerResponse::Handled;
  });
  MemoryStream stream("GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  bool closed = false;
  process_request(stream, true, closed, nullptr);
  set_pre_routing_handler(nullptr);  // HttpServer sets its own afterwards
  svr_sock_ = INVALID_SOCKET;
  if (stream.response().find("0\r\n\r\n") == std::string::npos) {
    spdlog::warn("priming the HTTP library's chunked writer did not complete");
  }
}

ConnectionServer::~ConnectionServer() { shutdown_connections(); }

void ConnectionServer::after_bind() {
  const auto socket = svr_sock_.load();
  if (socket == INVALID_SOCKET) return;
  ::listen(socket, SOMAXCONN);  // Linux: updates the backlog
}

void ConnectionServer::shutdown_connections() {
  waiter_.stop();
  workers_.shutdown();
}

bool ConnectionServer::process_and_close_socket(socket_t sock) {
  const int on = 1;
  ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
  return waiter_.add(sock, limits_.read_timeout, 0);
}

void ConnectionServer::serve(int socket, std::size_t head_bytes, int served) {
  bool keep = false;
  try {
    ConnectionStream stream(socket, limits_);
    if (stream.load_head(head_bytes)) {
      const bool close_connection = served + 1 >= limits_.max_requests_per_connection || stopping();
      bool connection_closed = false;
      const bool ok = process_request(stream, close_connection, connection_closed, nullptr);
      keep = ok && !connection_closed && !close_connection && !stopping();
    }
  } catch (const std::exception& e) {
    spdlog::error("connection: {}", e.what());
  } catch (...) {
    spdlog::error("connection: unknown exception");
  }
  if (keep) {
    waiter_.add(socket, limits_.keep_alive_timeout, served + 1);  // closes it once stopped
  } else {
    close_socket(socket);
  }
}

}  // namespace cdnc::server
