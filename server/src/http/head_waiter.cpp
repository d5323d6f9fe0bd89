// The HeadWaiter (connection_server.hpp): one epoll thread holds every connection whose next
// request head is not complete yet, answers 408 / 414 / 431 itself, and hands a connection to a
// worker once its whole head is in the socket buffer.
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
    case 400: return "Bad Request";
    case 408: return "Request Timeout";
    case 414: return "URI Too Long";
    case 431: return "Request Header Fields Too Large";
    default: return "Error";
  }
}

}  // namespace

std::string connection_error_response(int status, const std::string& message,
                                      const std::string& extra_headers) {
  const std::string body = R"({"error":")" + message + R"(","field":null})";
  return "HTTP/1.1 " + std::to_string(status) + " " + reason_phrase(status) +
         "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
         "\r\nCache-Control: no-store\r\n" + extra_headers + "Connection: close\r\n\r\n" + body;
}

std::string head_framing_problem(std::string_view head) {
  for (std::size_t i = 0; i < head.size(); ++i) {
    const auto c = static_cast<unsigned char>(head[i]);
    if (c == '\r') {
      if (i + 1 >= head.size() || head[i + 1] != '\n') return "a CR not followed by LF in the request head";
      ++i;
      // A line that starts with a space or a tab continues the previous one (obs-fold).
      if (i + 1 < head.size() && (head[i + 1] == ' ' || head[i + 1] == '\t')) {
        return "a folded header line (obs-fold)";
      }
    } else if (c == '\n') {
      return "a bare LF (not CRLF) in the request head";
    } else if ((c < 0x20 && c != '\t') || c == 0x7f) {
      return "a control character in the request head";
    }
  }
  return {};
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

void HeadWaiter::linger(int socket) {
  std::lock_guard lock(mutex_);
  if (stopped_) {
    close_socket(socket);
    return;
  }
  ::shutdown(socket, SHUT_WR);
  Entry& entry = entries_[socket];
  entry = Entry{};
  entry.lingering = true;
  set_deadline_locked(socket, entry, SteadyClock::now() + kLinger);
  epoll_event event{};
  event.events = EPOLLIN | EPOLLRDHUP | EPOLLET;
  event.data.fd = socket;
  if (::epoll_ctl(epoll_, EPOLL_CTL_ADD, socket, &event) != 0) close_locked(socket);
  // Bytes already waiting are reported by the add (edge-triggered: a first edge).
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
  const std::string response = connection_error_response(status, message, limits_.extra_headers);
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

}  // namespace cdnc::server
