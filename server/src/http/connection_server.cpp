// The connection front (connection_server.hpp): the on-demand worker pool, the bounded socket
// stream around httplib's request parser, and ConnectionServer (the HeadWaiter: head_waiter.cpp).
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

//! Set by close_after_response() while a worker serves a request on this thread.
thread_local bool close_requested = false;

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

//! The httplib::Stream a worker serves a request through. The head, which the HeadWaiter saw
//! complete in the socket buffer, is read in one go; nothing past the request is ever read,
//! so the connection's next request stays in the socket for the HeadWaiter.
class ConnectionStream : public httplib::Stream {
 public:
  ConnectionStream(int socket, const ConnectionLimits& limits)
      : socket_(socket), limits_(limits),
        body_deadline_(SteadyClock::now() + limits.body_timeout) {}

  const std::string& head() const { return head_; }

  //! From now on, writes are kept instead of sent (a long poll's head: hand_long_poll_to_loop).
  void capture_writes() { capturing_ = true; }
  //! What was kept; writes are sent again from now on.
  std::string take_captured() {
    capturing_ = false;
    return std::move(captured_);
  }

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
    if (capturing_) {
      captured_.append(ptr, size);
      return static_cast<ssize_t>(size);
    }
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
  bool capturing_ = false;
  std::string captured_;
};

//! The request a worker is serving on this thread through ConnectionServer::serve, and what its
//! handler handed to the StreamLoop (hand_stream_to_loop, hand_long_poll_to_loop).
struct Serving {
  ConnectionStream* stream = nullptr;
  std::shared_ptr<StreamSpec> offered;  ///< a stream or long poll the handler set up
  bool long_poll = false;
  bool handed = false;  ///< httplib wrote the head and called the provider: the loop's now
};
thread_local Serving* serving = nullptr;

//! The stand-in length of a long poll's captured head (hand_long_poll_to_loop).
constexpr std::string_view kStandInLength = "\r\nContent-Length: 1\r\n";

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

bool hand_stream_to_loop(httplib::Response& res, StreamSpec& spec) {
  if (serving == nullptr) return false;
  serving->offered = std::make_shared<StreamSpec>(std::move(spec));
  serving->long_poll = false;
  // httplib calls the provider after writing the head (never for HEAD, nor once stopping).
  res.set_chunked_content_provider("text/event-stream", [](std::size_t, httplib::DataSink&) {
    if (serving != nullptr) serving->handed = true;
    return false;  // httplib stops here; ConnectionServer::serve passes the socket on
  });
  return true;
}

bool hand_long_poll_to_loop(httplib::Response& res, StreamSpec& spec, const std::string& content_type) {
  if (serving == nullptr) return false;
  serving->offered = std::make_shared<StreamSpec>(std::move(spec));
  serving->long_poll = true;
  // The next write on this connection is the head (no 100-continue: a GET).
  serving->stream->capture_writes();
  // A provider of a known length: httplib then neither chunks nor compresses the body.
  res.status = 200;
  res.set_content_provider(1, content_type, [](std::size_t, std::size_t, httplib::DataSink&) {
    if (serving != nullptr) serving->handed = true;
    return false;
  });
  return true;
}

void close_after_response() { close_requested = true; }
bool close_after_response_requested() { return close_requested; }
void reset_close_after_response() { close_requested = false; }

void close_socket(int socket) {
  ::shutdown(socket, SHUT_RDWR);
  ::close(socket);
}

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

// ---- ConnectionServer ---------------------------------------------------------------------

ConnectionServer::ConnectionServer(const ConnectionLimits& limits)
    : limits_(limits),
      workers_(limits.max_threads, limits.kept_threads, limits.retire_after),
      waiter_(limits_, [this](int socket, std::size_t head_bytes, int served) {
        if (!workers_.submit([this, socket, head_bytes, served] { serve(socket, head_bytes, served); })) {
          close_socket(socket);
        }
      }),
      streams_(limits_.write_timeout, [this](int socket, int served) {
        waiter_.add(socket, limits_.keep_alive_timeout, served);  // closes it once stopped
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
  workers_.shutdown();  // a last worker may still hand a stream to the loop
  streams_.stop();
}

bool ConnectionServer::process_and_close_socket(socket_t sock) {
  const int on = 1;
  ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
  return waiter_.add(sock, limits_.read_timeout, 0);
}

void ConnectionServer::serve(int socket, std::size_t head_bytes, int served) {
  bool keep = false;
  bool linger = false;
  close_requested = false;
  Serving state;
  try {
    ConnectionStream stream(socket, limits_);
    state.stream = &stream;
    if (stream.load_head(head_bytes)) {
      if (const std::string problem = head_framing_problem(stream.head()); !problem.empty()) {
        const std::string response = connection_error_response(400, problem, limits_.extra_headers);
        stream.write(response.data(), response.size());
        spdlog::info("- (connection) 400 {}", problem);
        linger = true;
      } else {
        const bool close_connection = served + 1 >= limits_.max_requests_per_connection || stopping();
        bool connection_closed = false;
        serving = &state;
        const bool ok = process_request(stream, close_connection, connection_closed, nullptr);
        serving = nullptr;
        linger = close_requested;
        const bool reusable = !connection_closed && !close_connection && !stopping() && !linger;
        if (state.offered && state.handed) {
          // The head is out (or captured): the rest of the response is the StreamLoop's.
          std::string head = state.long_poll ? stream.take_captured() : std::string();
          close_requested = false;
          streams_.add(socket, std::move(*state.offered), reusable, served + 1, std::move(head),
                       std::string(kStandInLength));
          return;
        }
        if (state.offered && state.long_poll) {
          // Not handed over (httplib stopping): answer now, on this thread.
          std::string head = stream.take_captured();
          const std::string body = state.offered->answer();
          const std::size_t at = head.find(kStandInLength);
          if (at != std::string::npos) {
            head.replace(at, kStandInLength.size(),
                         "\r\nContent-Length: " + std::to_string(body.size()) + "\r\n");
            head += body;
            for (std::size_t sent = 0; sent < head.size();) {
              const ssize_t n = stream.write(head.data() + sent, head.size() - sent);
              if (n <= 0) break;
              sent += static_cast<std::size_t>(n);
            }
          }
          keep = false;
        } else {
          keep = ok && reusable;
        }
      }
    }
  } catch (const std::exception& e) {
    spdlog::error("connection: {}", e.what());
  } catch (...) {
    spdlog::error("connection: unknown exception");
  }
  serving = nullptr;
  state.offered.reset();  // a stream not handed over (HEAD, stopping) frees its slot
  close_requested = false;
  if (keep) {
    waiter_.add(socket, limits_.keep_alive_timeout, served + 1);  // closes it once stopped
  } else if (linger) {
    waiter_.linger(socket);  // the answer is out; what the client still sends is discarded
  } else {
    close_socket(socket);
  }
}

}  // namespace cdnc::server
