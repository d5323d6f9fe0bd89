// The StreamLoop (stream_loop.hpp): event streams and long polls on one epoll thread.
#include "http/stream_loop.hpp"

#include <spdlog/spdlog.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string_view>

namespace cdnc::server {

namespace {

using SteadyClock = std::chrono::steady_clock;
using SteadyTime = SteadyClock::time_point;
using std::chrono::milliseconds;

//! Readiness events taken from one epoll_wait (more wait for the next call).
constexpr int kLoopBatch = 512;
//! The loop wakes at least this often (to see stop()) when no deadline is nearer.
constexpr milliseconds kLoopTick{1000};
//! Pieces of one sendmsg() (below the kernel's IOV_MAX of 1024).
constexpr std::size_t kIovecs = 256;
//! Batches one stream writes in a row before the others get their turn (--event-interval 0
//! and a long backlog would otherwise hold the loop).
constexpr int kBatchesPerTurn = 4;

// Bytes every stream shares: the chunk of a keep-alive comment, a chunk's CRLF, the last chunk.
const std::string kKeepAliveChunk = [] {
  char size[16];
  std::snprintf(size, sizeof size, "%zx\r\n", kKeepAliveComment.size());
  return std::string(size) + std::string(kKeepAliveComment) + "\r\n";
}();
constexpr std::string_view kChunkEnd = "\r\n";
constexpr std::string_view kLastChunk = "0\r\n\r\n";

void close_both_ways(int socket) {
  ::shutdown(socket, SHUT_RDWR);
  ::close(socket);
}

}  // namespace

//! One stream or long poll, owned by the loop's thread.
struct StreamLoop::Stream {
  //! Bytes to write: a view into a shared event text (held) or into the stream's own buffers.
  struct Piece {
    EventText hold;
    const char* data;
    std::size_t size;
  };

  std::uint64_t id = 0;
  int socket = -1;
  StreamSpec spec;
  bool reuse = false;
  int served = 0;
  std::string head;          ///< a long poll's captured head
  std::string length_field;  ///< …and its Content-Length line to fill in
  std::string body;          ///< a long poll's answer, once made

  std::vector<Piece> pending;
  std::size_t first = 0;   ///< pending[first] is the next piece to write…
  std::size_t offset = 0;  ///< …from this byte
  char chunk_head[24] = {};
  bool ending = false;     ///< the last chunk (or a long poll's answer) is queued
  bool writing = false;    ///< EPOLLOUT is watched
  SteadyTime last_write{};   ///< of anything, keep-alive comments too
  SteadyTime last_events{};  ///< of the last batch of events
  SteadyTime write_deadline{};  ///< pending bytes must move by then
  SteadyTime timer = SteadyTime::max();  ///< its entry in timers_
};

StreamLoop::StreamLoop(milliseconds write_timeout, Reuse reuse)
    : write_timeout_(write_timeout), reuse_(std::move(reuse)) {
  epoll_ = ::epoll_create1(EPOLL_CLOEXEC);
  wake_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (epoll_ < 0 || wake_ < 0) throw std::runtime_error(std::string("epoll: ") + std::strerror(errno));
  epoll_event event{};
  event.events = EPOLLIN;
  event.data.u64 = 0;
  ::epoll_ctl(epoll_, EPOLL_CTL_ADD, wake_, &event);
  thread_ = std::thread([this] { loop(); });
}

StreamLoop::~StreamLoop() {
  stop();
  ::close(epoll_);
  ::close(wake_);
}

void StreamLoop::wake() {
  const std::uint64_t one = 1;
  [[maybe_unused]] const auto n = ::write(wake_, &one, sizeof one);
}

bool StreamLoop::add(int socket, StreamSpec spec, bool reuse, int served, std::string head,
                     std::string length_field) {
  {
    std::lock_guard lock(mutex_);
    if (!stopped_) {
      incoming_.push_back({socket, std::move(spec), reuse, served, std::move(head), std::move(length_field)});
      ++count_;
      if (incoming_.size() == 1) wake();
      return true;
    }
  }
  close_both_ways(socket);
  return false;  // `spec` (its slot) is released here
}

void StreamLoop::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopped_) return;
    stopped_ = true;
  }
  wake();
  if (thread_.joinable()) thread_.join();
}

std::size_t StreamLoop::size() const {
  std::lock_guard lock(mutex_);
  return count_;
}

void StreamLoop::loop() {
  std::vector<epoll_event> events(kLoopBatch);
  std::vector<Incoming> incoming;
  std::unordered_set<const EventLog*> ready;
  std::vector<std::uint64_t> ids;
  for (;;) {
    int timeout_ms = static_cast<int>(kLoopTick.count());
    if (!timers_.empty()) {
      const auto left = std::chrono::duration_cast<milliseconds>(timers_.begin()->first - SteadyClock::now());
      // +1: epoll_wait rounds down, and waking a little early would only spin.
      timeout_ms = static_cast<int>(std::clamp<long long>(left.count() + 1, 0, kLoopTick.count()));
    }
    const int n = ::epoll_wait(epoll_, events.data(), static_cast<int>(events.size()), timeout_ms);
    if (n < 0 && errno != EINTR) {
      spdlog::error("event streams: epoll_wait: {}", std::strerror(errno));
      break;
    }
    auto now = SteadyClock::now();
    for (int i = 0; i < n; ++i) {
      const epoll_event& event = events[static_cast<std::size_t>(i)];
      // epoll_event is packed on x86-64: its 64-bit data is misaligned, so it is copied out
      // before anything takes a reference to it (UBSan reports the binding).
      const std::uint64_t key = event.data.u64;
      if (key == 0) {
        std::uint64_t count;
        [[maybe_unused]] const auto r = ::read(wake_, &count, sizeof count);
        continue;
      }
      const auto found = streams_.find(key);
      if (found == streams_.end()) continue;
      Stream& stream = *found->second;
      bool gone = (event.events & (EPOLLERR | EPOLLHUP | EPOLLRDHUP)) != 0;
      if (!gone && (event.events & EPOLLIN)) {
        // A client sends nothing more during a stream; readable with nothing to read is its
        // close. Bytes it does send stay for whoever reads the connection next.
        char byte;
        const ssize_t got = ::recv(stream.socket, &byte, 1, MSG_PEEK | MSG_DONTWAIT);
        gone = got == 0 || (got < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR);
      }
      if (gone) {
        end(stream.id, false, "disconnected");
        continue;
      }
      if (event.events & EPOLLOUT) pump(stream, now);
    }
    {
      std::lock_guard lock(mutex_);
      if (stopped_) break;
      incoming.swap(incoming_);
      ready.swap(ready_);
    }
    now = SteadyClock::now();
    for (auto& item : incoming) start(std::move(item));
    incoming.clear();
    for (const EventLog* log : ready) {
      const auto subscription = subscriptions_.find(log);
      if (subscription == subscriptions_.end()) continue;  // its last stream has ended
      ids.assign(subscription->second.streams.begin(), subscription->second.streams.end());
      for (const std::uint64_t id : ids) {
        const auto found = streams_.find(id);
        if (found != streams_.end()) pump(*found->second, now);
      }
    }
    ready.clear();
    // Deadlines that have passed, taken off first: a pump may schedule one at `now` again.
    ids.clear();
    while (!timers_.empty() && timers_.begin()->first <= now) {
      ids.push_back(timers_.begin()->second);
      timers_.erase(timers_.begin());
    }
    for (const std::uint64_t id : ids) {
      const auto found = streams_.find(id);
      if (found == streams_.end()) continue;
      found->second->timer = SteadyTime::max();
      pump(*found->second, now);
    }
  }
  // Stopped: every stream ends here, its socket closed.
  for (auto& item : incoming) close_both_ways(item.socket);
  incoming.clear();
  while (!streams_.empty()) end(streams_.begin()->first, false, "server stopping");
  std::lock_guard lock(mutex_);
  for (auto& item : incoming_) close_both_ways(item.socket);
  incoming_.clear();
  count_ = 0;
}

void StreamLoop::start(Incoming incoming) {
  auto owned = std::make_unique<Stream>();
  Stream& stream = *owned;
  stream.id = next_id_++;
  stream.socket = incoming.socket;
  stream.spec = std::move(incoming.spec);
  stream.reuse = incoming.reuse;
  stream.served = incoming.served;
  stream.head = std::move(incoming.head);
  stream.length_field = std::move(incoming.length_field);
  stream.last_write = SteadyClock::now();
  stream.last_events = SteadyTime{};
  streams_.emplace(stream.id, std::move(owned));

  epoll_event event{};
  // Edge-triggered: the peek above leaves bytes in place; each new segment, the peer's close
  // and (while watched) room to write are new edges.
  event.events = EPOLLIN | EPOLLRDHUP | EPOLLET;
  event.data.u64 = stream.id;
  if (::epoll_ctl(epoll_, EPOLL_CTL_ADD, stream.socket, &event) != 0) {
    end(stream.id, false, "cannot watch the socket");
    return;
  }
  const EventLog* log = stream.spec.log;
  auto [subscription, first] = subscriptions_.try_emplace(log);
  if (first) {
    // Called under the log's lock from the job's threads: only a note for the loop.
    subscription->second.token = log->subscribe([this, log] {
      std::lock_guard lock(mutex_);
      if (ready_.insert(log).second && ready_.size() == 1) wake();
    });
  }
  subscription->second.streams.insert(stream.id);
  // Subscribed before this first look: nothing stored in between goes unnoticed.
  pump(stream, SteadyClock::now());
}

void StreamLoop::schedule(Stream& stream, SteadyTime when) {
  if (stream.timer == when) return;
  if (stream.timer != SteadyTime::max()) timers_.erase({stream.timer, stream.id});
  stream.timer = when;
  if (when != SteadyTime::max()) timers_.insert({when, stream.id});
}

void StreamLoop::watch_output(Stream& stream, bool on) {
  if (stream.writing == on) return;
  stream.writing = on;
  epoll_event event{};
  event.events = EPOLLIN | EPOLLRDHUP | EPOLLET | (on ? EPOLLOUT : 0u);
  event.data.u64 = stream.id;
  ::epoll_ctl(epoll_, EPOLL_CTL_MOD, stream.socket, &event);
}

StreamLoop::Flush StreamLoop::flush(Stream& stream, SteadyTime now) {
  iovec vectors[kIovecs];
  while (stream.first < stream.pending.size()) {
    std::size_t count = 0;
    for (std::size_t i = stream.first; i < stream.pending.size() && count < kIovecs; ++i, ++count) {
      const auto& piece = stream.pending[i];
      const std::size_t skip = i == stream.first ? stream.offset : 0;
      vectors[count].iov_base = const_cast<char*>(piece.data + skip);
      vectors[count].iov_len = piece.size - skip;
    }
    msghdr message{};
    message.msg_iov = vectors;
    message.msg_iovlen = count;
    const ssize_t sent = ::sendmsg(stream.socket, &message, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (sent < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        watch_output(stream, true);
        return Flush::blocked;
      }
      return Flush::failed;
    }
    stream.write_deadline = now + write_timeout_;  // it moved
    auto left = static_cast<std::size_t>(sent);
    while (left > 0) {
      const std::size_t rest = stream.pending[stream.first].size - stream.offset;
      if (left < rest) {
        stream.offset += left;
        left = 0;
      } else {
        left -= rest;
        stream.pending[stream.first].hold.reset();
        ++stream.first;
        stream.offset = 0;
      }
    }
  }
  stream.pending.clear();
  if (stream.pending.capacity() > 64) stream.pending.shrink_to_fit();
  stream.first = 0;
  stream.offset = 0;
  watch_output(stream, false);
  return Flush::done;
}

void StreamLoop::queue_events(Stream& stream, const std::vector<EventText>& events) {
  std::size_t bytes = 0;
  for (const auto& text : events) bytes += text->size();
  std::snprintf(stream.chunk_head, sizeof stream.chunk_head, "%zx\r\n", bytes);
  stream.pending.push_back({nullptr, stream.chunk_head, std::strlen(stream.chunk_head)});
  for (const auto& text : events) stream.pending.push_back({text, text->data(), text->size()});
  stream.pending.push_back({nullptr, kChunkEnd.data(), kChunkEnd.size()});
}

void StreamLoop::pump(Stream& stream, SteadyTime now) {
  if (stream.spec.answer) {
    pump_long_poll(stream, now);
    return;
  }
  const EventLog& log = *stream.spec.log;
  const auto interval = stream.spec.event_interval;
  const auto keep_alive = stream.spec.keep_alive_interval;
  for (int batches = 0;;) {
    if (stream.first < stream.pending.size()) {
      if (now >= stream.write_deadline && stream.write_deadline != SteadyTime{}) {
        // Nothing moved for the write timeout: a subscriber that stopped reading.
        end(stream.id, false, "dropped: it read nothing for the write timeout");
        return;
      }
      const Flush flushed = flush(stream, now);
      if (flushed == Flush::failed) {
        end(stream.id, false, "disconnected");
        return;
      }
      if (flushed == Flush::blocked) {
        schedule(stream, stream.write_deadline);
        return;
      }
    }
    if (stream.ending) {
      end(stream.id, stream.reuse, "stream complete");
      return;
    }
    // Nothing pending: what may go out now. Events once an interval after the last batch
    // (each at once after a quiet spell), the end at once.
    const EventLog::News news = log.news(stream.spec.cursor);
    const SteadyTime due = stream.last_events + interval;
    if (news.complete || (news.events && now >= due)) {
      if (batches == kBatchesPerTurn) {
        schedule(stream, now);  // after the others
        return;
      }
      ++batches;
      const EventLog::Chunks chunks =
          log.take_after(stream.spec.cursor, EventLog::kMaxBatchBytes, stream.spec.only_status);
      if (chunks.last_id > stream.spec.cursor) {
        stream.spec.cursor = chunks.last_id;
        stream.last_events = now;
      }
      // Filtered, a batch may hold nothing to send: the cursor moves past it all the same.
      if (!chunks.events.empty()) queue_events(stream, chunks.events);
      if (chunks.finished) {
        stream.pending.push_back({nullptr, kLastChunk.data(), kLastChunk.size()});
        stream.ending = true;
      }
      if (!stream.pending.empty()) {
        stream.last_write = now;
        stream.write_deadline = now + write_timeout_;
        continue;
      }
      if (!chunks.finished && log.news(stream.spec.cursor).events) continue;  // re-checked for its interval
    } else if (now - stream.last_write >= keep_alive) {
      stream.pending.push_back({nullptr, kKeepAliveChunk.data(), kKeepAliveChunk.size()});
      stream.last_write = now;
      stream.write_deadline = now + write_timeout_;
      continue;
    }
    SteadyTime next = stream.last_write + keep_alive;
    if (news.events) next = std::min(next, due);
    schedule(stream, std::max(next, now));
    return;
  }
}

void StreamLoop::pump_long_poll(Stream& stream, SteadyTime now) {
  if (stream.pending.empty() && !stream.ending) {
    if (!stream.spec.log->closed() && now < stream.spec.until) {
      schedule(stream, stream.spec.until);
      return;
    }
    // The log closes with the final status (and at shutdown, which cancels every run).
    stream.body = stream.spec.answer();
    const std::size_t at = stream.head.find(stream.length_field);
    if (stream.length_field.empty() || at == std::string::npos) {
      end(stream.id, false, "the captured response head has no Content-Length to fill in");
      return;
    }
    stream.head.replace(at, stream.length_field.size(),
                        "\r\nContent-Length: " + std::to_string(stream.body.size()) + "\r\n");
    stream.pending.push_back({nullptr, stream.head.data(), stream.head.size()});
    if (!stream.body.empty()) stream.pending.push_back({nullptr, stream.body.data(), stream.body.size()});
    stream.ending = true;
    stream.write_deadline = now + write_timeout_;
  }
  if (now >= stream.write_deadline) {
    end(stream.id, false, "dropped: it read nothing for the write timeout");
    return;
  }
  const Flush flushed = flush(stream, now);
  if (flushed == Flush::failed) {
    end(stream.id, false, "disconnected");
  } else if (flushed == Flush::blocked) {
    schedule(stream, stream.write_deadline);
  } else {
    end(stream.id, stream.reuse, "answered");
  }
}

void StreamLoop::end(std::uint64_t id, bool reuse, const char* why) {
  const auto found = streams_.find(id);
  if (found == streams_.end()) return;
  std::unique_ptr<Stream> stream = std::move(found->second);
  streams_.erase(found);
  schedule(*stream, SteadyTime::max());
  if (const auto subscription = subscriptions_.find(stream->spec.log); subscription != subscriptions_.end()) {
    subscription->second.streams.erase(id);
    if (subscription->second.streams.empty()) {
      stream->spec.log->unsubscribe(subscription->second.token);
      subscriptions_.erase(subscription);
    }
  }
  ::epoll_ctl(epoll_, EPOLL_CTL_DEL, stream->socket, nullptr);
  spdlog::debug("{}: subscriber left at event {} ({})", stream->spec.name, stream->spec.cursor, why);
  const int socket = stream->socket;
  const int served = stream->served;
  stream->pending.clear();
  stream.reset();  // the log's owner and the --max-streams slot, after the unsubscribe
  {
    std::lock_guard lock(mutex_);
    --count_;
  }
  if (reuse && reuse_) {
    reuse_(socket, served);
  } else {
    close_both_ways(socket);
  }
}

}  // namespace cdnc::server
