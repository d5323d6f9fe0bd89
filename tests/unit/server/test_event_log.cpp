// The server's EventLog (append, stored, resume, close, ?only=status, the wake-ups it pushes) and
// the StreamLoop that writes streams from it, in-process: each StreamLoop case talks to the loop
// through a socketpair, as a client would through TCP.
#include <doctest/doctest.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "http/stream_loop.hpp"
#include "jobs/events.hpp"

using namespace cdnc::server;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

std::string joined(const std::vector<EventText>& events) {
  std::string text;
  for (const auto& event : events) text += *event;
  return text;
}

//! A log of `count` sample events "{"i":N}", the first `stored` of them stored.
void fill(EventLog& log, int count, int stored) {
  for (int i = 1; i <= count; ++i) log.append(EventType::sample, "{\"i\":" + std::to_string(i) + "}");
  log.mark_stored(static_cast<std::uint64_t>(stored));
}

//! Reads from `fd` until `until(text)` holds, the peer closes, or `timeout` passes.
template <class Until>
std::string read_until(int fd, Until until, std::chrono::milliseconds timeout, bool* closed = nullptr) {
  std::string text;
  const auto deadline = Clock::now() + timeout;
  if (closed) *closed = false;
  while (!until(text)) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) break;
    pollfd pfd{fd, POLLIN, 0};
    if (::poll(&pfd, 1, static_cast<int>(left.count())) <= 0) continue;
    char buffer[65536];
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) {
      if (closed) *closed = true;
      break;
    }
    text.append(buffer, static_cast<std::size_t>(n));
  }
  return text;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

struct Pair {
  int fds[2] = {-1, -1};
  Pair() { REQUIRE(::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) == 0); }
  ~Pair() {
    if (fds[1] >= 0) ::close(fds[1]);
  }
  int server() const { return fds[0]; }  // owned by the loop once added
  int client() const { return fds[1]; }
};

//! A StreamSpec of `log` whose hold reports its release.
StreamSpec spec_of(const EventLog& log, const std::shared_ptr<int>& token) {
  StreamSpec spec;
  spec.hold = token;
  spec.log = &log;
  spec.name = "test";
  spec.event_interval = 0ms;
  return spec;
}

}  // namespace

TEST_CASE("EventLog: events are sent once stored, with ids from 1, formatted as sent") {
  EventLog log;
  CHECK(log.append(EventType::sample, "{\"t\":0}") == 1);
  CHECK(log.append(EventType::iteration, "{\"k\":1}") == 2);
  CHECK(log.size() == 2);
  CHECK(log.take_after(0).events.empty());  // not stored yet
  CHECK_FALSE(log.news(0).events);
  log.mark_stored(1);
  CHECK(log.news(0).events);
  auto chunks = log.take_after(0);
  CHECK(joined(chunks.events) == "id: 1\nevent: sample\ndata: {\"t\":0}\n\n");
  CHECK(chunks.last_id == 1);
  CHECK_FALSE(chunks.finished);
  log.mark_stored(5);  // beyond what exists: as many as there are
  chunks = log.take_after(1);
  CHECK(joined(chunks.events) == "id: 2\nevent: iteration\ndata: {\"k\":1}\n\n");
  CHECK(chunks.last_id == 2);
  CHECK(log.take_after(2).events.empty());
  log.mark_stored(1);  // never backwards
  CHECK(log.take_after(1).last_id == 2);
}

TEST_CASE("EventLog: a subscriber resumes from its cursor, and past a closed log's end gets done again") {
  EventLog log;
  fill(log, 5, 5);
  CHECK(log.take_after(3).events.size() == 2);
  CHECK(log.take_after(3).events.front()->rfind("id: 4\n", 0) == 0);
  CHECK(log.close("{\"status\":\"done\"}", "{}"));
  CHECK_FALSE(log.close("{}", "{}"));
  CHECK(log.append(EventType::sample, "{}") == 0);
  CHECK(log.size() == 7);
  CHECK(log.closed());
  // Closed, not yet stored: nothing more to send and not finished.
  auto chunks = log.take_after(5);
  CHECK(chunks.events.empty());
  CHECK_FALSE(chunks.finished);
  CHECK_FALSE(log.news(5).complete);
  log.mark_stored(7);
  CHECK(log.news(5).complete);
  chunks = log.take_after(5);
  CHECK(joined(chunks.events) == "id: 6\nevent: status\ndata: {\"status\":\"done\"}\n\nid: 7\nevent: done\ndata: {}\n\n");
  CHECK(chunks.finished);
  CHECK(chunks.last_id == 7);
  // At or after the last id (a client that saw done, or a crashed server's later ids).
  for (const std::uint64_t cursor : {7u, 8u, 1000u}) {
    chunks = log.take_after(cursor);
    REQUIRE(chunks.events.size() == 1);
    CHECK(*chunks.events.front() == "id: 7\nevent: done\ndata: {}\n\n");
    CHECK(chunks.finished);
  }
}

TEST_CASE("EventLog: only=status keeps status and done events, the cursor moving past the others") {
  EventLog log;
  log.append(EventType::status, "{\"status\":\"running\"}");
  fill(log, 3, 0);
  log.close("{\"status\":\"done\"}", "{}");
  log.mark_stored(log.size());
  const auto chunks = log.take_after(0, EventLog::kMaxBatchBytes, true);
  REQUIRE(chunks.events.size() == 3);
  CHECK(chunks.events[0]->rfind("id: 1\nevent: status\n", 0) == 0);
  CHECK(chunks.events[1]->rfind("id: 5\nevent: status\n", 0) == 0);
  CHECK(chunks.events[2]->rfind("id: 6\nevent: done\n", 0) == 0);
  CHECK(chunks.last_id == 6);
  CHECK(chunks.finished);
  // Samples alone after the cursor: nothing to send, the cursor past them all the same.
  EventLog samples;
  fill(samples, 4, 4);
  const auto none = samples.take_after(0, EventLog::kMaxBatchBytes, true);
  CHECK(none.events.empty());
  CHECK(none.last_id == 4);
  // The same filter as status_events() on the text.
  std::string all;
  for (const auto& text : log.take_after(0).events) all += *text;
  CHECK(status_events(all) == joined(chunks.events));
}

TEST_CASE("EventLog: a log of stored events is closed and complete, its status events known") {
  EventLog log(std::vector<std::string>{format_event(1, EventType::sample, "{}"),
                                        format_event(2, EventType::status, "{\"status\":\"done\"}"),
                                        format_event(3, EventType::done, "{}")});
  CHECK(log.closed());
  CHECK(log.news(0).complete);
  CHECK(log.take_after(0).events.size() == 3);
  CHECK(log.take_after(0, EventLog::kMaxBatchBytes, true).events.size() == 2);
  CHECK(log.events_after(1) == std::vector<std::string>{format_event(2, EventType::status, "{\"status\":\"done\"}"),
                                                       format_event(3, EventType::done, "{}")});
  CHECK(log.events_after(3).empty());
  CHECK(log.wait_closed(Clock::now()));
}

TEST_CASE("EventLog: a batch stops after the event that reaches max_bytes, and always holds one") {
  EventLog log;
  fill(log, 10, 10);
  const std::size_t one = log.take_after(0, 1).events.front()->size();
  CHECK(log.take_after(0, 1).events.size() == 1);
  CHECK(log.take_after(0, 0).events.size() == 1);
  CHECK(log.take_after(0, one + 1).events.size() == 2);
  CHECK(log.take_after(0, 3 * one).events.size() == 3);
}

TEST_CASE("EventLog: subscribers share the event texts, never copies") {
  EventLog log;
  fill(log, 2, 2);
  const auto a = log.take_after(0);
  const auto b = log.take_after(0);
  REQUIRE(a.events.size() == 2);
  CHECK(a.events[0].get() == b.events[0].get());
  CHECK(a.events[0].use_count() == 3);  // the log's and two subscribers'
}

TEST_CASE("EventLog: mark_stored and close push a wake-up to subscribers; append alone does not") {
  EventLog log;
  std::atomic<int> woken{0};
  const auto token = log.subscribe([&] { ++woken; });
  CHECK(log.subscribers() == 1);
  log.append(EventType::sample, "{}");
  CHECK(woken == 0);
  log.mark_stored(1);
  CHECK(woken == 1);
  log.mark_stored(1);  // nothing new
  CHECK(woken == 1);
  log.close("{}", "{}");
  CHECK(woken == 2);
  log.mark_stored(3);
  CHECK(woken == 3);
  log.unsubscribe(token);
  CHECK(log.subscribers() == 0);
  EventLog other;
  const auto second = other.subscribe([&] { ++woken; });
  other.unsubscribe(second);
  fill(other, 1, 1);
  CHECK(woken == 3);
}

TEST_CASE("EventLog: read_after waits for a first stored event, then gathers until not_before") {
  EventLog log;
  // Nothing comes: it returns after the timeout, empty.
  auto start = Clock::now();
  auto batch = log.read_after(0, 30ms);
  CHECK(batch.text.empty());
  CHECK(Clock::now() - start >= 25ms);
  // One stored from another thread wakes it.
  std::thread writer([&] {
    std::this_thread::sleep_for(20ms);
    fill(log, 1, 1);
  });
  batch = log.read_after(0, 5s);
  writer.join();
  CHECK(batch.last_id == 1);
  // With not_before ahead it waits for it, taking whatever came meanwhile.
  std::thread more([&] {
    log.append(EventType::sample, "{}");
    log.mark_stored(2);
    std::this_thread::sleep_for(10ms);
    log.append(EventType::sample, "{}");
    log.mark_stored(3);
  });
  start = Clock::now();
  batch = log.read_after(1, 5s, Clock::now() + 150ms);
  more.join();
  CHECK(Clock::now() - start >= 100ms);
  CHECK(batch.last_id == 3);
  // …but no longer than the log's end.
  std::thread closer([&] {
    std::this_thread::sleep_for(10ms);
    log.close("{}", "{}");
    log.mark_stored(5);
  });
  start = Clock::now();
  batch = log.read_after(3, 5s, Clock::now() + 5s);
  closer.join();
  CHECK(Clock::now() - start < 3s);
  CHECK(batch.finished);
  CHECK(batch.last_id == 5);
}

TEST_CASE("EventLog: wait_closed returns at the close or the deadline") {
  EventLog log;
  CHECK_FALSE(log.wait_closed(Clock::now() + 20ms));
  std::thread closer([&] {
    std::this_thread::sleep_for(20ms);
    log.close("{}", "{}");
  });
  CHECK(log.wait_closed(Clock::now() + 5s));
  closer.join();
}

TEST_CASE("EventLog: one writer and many readers and subscribers at once (run under TSan)") {
  EventLog log;
  constexpr int kEvents = 2000;
  std::atomic<int> woken{0};
  const auto subscribed = log.subscribe([&] { ++woken; });
  std::thread writer([&] {
    for (int i = 1; i <= kEvents; ++i) {
      log.append(EventType::sample, "{\"i\":" + std::to_string(i) + "}");
      if (i % 7 == 0) log.mark_stored(static_cast<std::uint64_t>(i));
    }
    log.close("{}", "{}");
    log.mark_stored(kEvents + 2);
  });
  std::vector<std::thread> readers;
  std::atomic<int> complete{0};
  for (int r = 0; r < 4; ++r) {
    readers.emplace_back([&, r] {
      const auto token = log.subscribe([&] { ++woken; });
      std::uint64_t cursor = 0;
      std::uint64_t expected = 1;
      bool ordered = true;
      for (;;) {
        const auto batch = r % 2 ? log.take_after(cursor) : EventLog::Chunks{};
        EventLog::Chunks chunks = batch;
        if (r % 2 == 0) {
          const auto text = log.read_after(cursor, 5ms);
          chunks.last_id = text.last_id;
          chunks.finished = text.finished;
          expected = text.last_id + 1;
        } else {
          for (const auto& event : chunks.events) {
            ordered = ordered && event->rfind("id: " + std::to_string(expected) + "\n", 0) == 0;
            ++expected;
          }
        }
        cursor = chunks.last_id;
        if (chunks.finished) break;
        if (r % 2) std::this_thread::yield();
      }
      log.unsubscribe(token);
      if (ordered && cursor == kEvents + 2) ++complete;
    });
  }
  writer.join();
  for (auto& reader : readers) reader.join();
  CHECK(complete == 4);
  CHECK(woken > 0);
  log.unsubscribe(subscribed);
  CHECK(log.subscribers() == 0);
}

// ---- StreamLoop -----------------------------------------------------------------------------

TEST_CASE("StreamLoop: a stream gets each stored batch as one chunk, the end as the last chunk, and its connection back") {
  EventLog log;
  fill(log, 2, 2);
  std::atomic<int> reused{-1};
  std::atomic<int> reused_served{0};
  StreamLoop loop(2000ms, [&](int socket, int served) {
    reused = socket;
    reused_served = served;
  });
  Pair pair;
  auto token = std::make_shared<int>(0);
  REQUIRE(loop.add(pair.server(), spec_of(log, token), true, 3));
  CHECK(loop.size() == 1);
  const std::string first = format_event(1, EventType::sample, "{\"i\":1}") + format_event(2, EventType::sample, "{\"i\":2}");
  char size[16];
  std::snprintf(size, sizeof size, "%zx\r\n", first.size());
  std::string got = read_until(pair.client(), [&](const std::string& t) { return t.size() >= first.size() + 7; }, 5s);
  CHECK(got == size + first + "\r\n");
  // A later event, then the end.
  log.append(EventType::iteration, "{}");
  log.mark_stored(3);
  got = read_until(pair.client(), [](const std::string& t) { return contains(t, "event: iteration"); }, 5s);
  CHECK(contains(got, "id: 3\nevent: iteration\ndata: {}\n\n"));
  log.close("{\"status\":\"done\"}", "{}");
  log.mark_stored(5);
  got = read_until(pair.client(), [](const std::string& t) { return contains(t, "0\r\n\r\n"); }, 5s);
  CHECK(contains(got, "id: 5\nevent: done\ndata: {}\n\n\r\n0\r\n\r\n"));
  // Given back for the next request, its slot (the hold) released, unsubscribed.
  const auto deadline = Clock::now() + 5s;
  while (reused.load() < 0 && Clock::now() < deadline) std::this_thread::sleep_for(5ms);
  CHECK(reused.load() == pair.server());
  CHECK(reused_served.load() == 3);
  CHECK(token.use_count() == 1);
  CHECK(log.subscribers() == 0);
  CHECK(loop.size() == 0);
  ::close(pair.server());
  loop.stop();
}

TEST_CASE("StreamLoop: resume and only=status as the log gives them, and a finished log ends at once") {
  EventLog log;
  log.append(EventType::status, "{\"status\":\"running\"}");
  fill(log, 3, 0);
  log.close("{\"status\":\"done\"}", "{}");
  log.mark_stored(log.size());
  StreamLoop loop(2000ms, nullptr);
  Pair resumed;
  auto token = std::make_shared<int>(0);
  StreamSpec spec = spec_of(log, token);
  spec.cursor = 3;
  loop.add(resumed.server(), spec, false, 1);
  bool closed = false;
  std::string got = read_until(resumed.client(), [](const std::string&) { return false; }, 5s, &closed);
  CHECK(closed);  // not reused: closed after the last chunk
  CHECK_FALSE(contains(got, "id: 3\n"));
  CHECK(contains(got, "id: 4\nevent: sample"));
  CHECK(contains(got, "id: 6\nevent: done"));
  CHECK(got.size() >= 5);
  CHECK(got.substr(got.size() - 5) == "0\r\n\r\n");

  Pair filtered;
  spec.cursor = 0;
  spec.only_status = true;
  loop.add(filtered.server(), spec, false, 1);
  got = read_until(filtered.client(), [](const std::string&) { return false; }, 5s, &closed);
  CHECK(closed);
  CHECK(contains(got, "id: 1\nevent: status"));
  CHECK(contains(got, "id: 5\nevent: status"));
  CHECK_FALSE(contains(got, "event: sample"));
  loop.stop();
  CHECK(token.use_count() == 2);  // `spec` still holds one
}

TEST_CASE("StreamLoop: an idle stream gets keep-alive comments") {
  EventLog log;
  StreamLoop loop(2000ms, nullptr);
  Pair pair;
  auto token = std::make_shared<int>(0);
  StreamSpec spec = spec_of(log, token);
  spec.keep_alive_interval = 50ms;
  loop.add(pair.server(), std::move(spec), false, 1);
  const std::string got = read_until(pair.client(), [](const std::string& t) {
    std::size_t n = 0;
    for (std::size_t at = t.find(": keep-alive"); at != std::string::npos; at = t.find(": keep-alive", at + 1)) ++n;
    return n >= 2;
  }, 5s);
  CHECK(contains(got, "e\r\n: keep-alive\n\n\r\n"));
  loop.stop();
  CHECK(token.use_count() == 1);  // stop() ended it
  CHECK(log.subscribers() == 0);
}

TEST_CASE("StreamLoop: events that come faster than --event-interval go out in batches") {
  EventLog log;
  StreamLoop loop(2000ms, nullptr);
  Pair pair;
  auto token = std::make_shared<int>(0);
  StreamSpec spec = spec_of(log, token);
  spec.event_interval = 100ms;
  loop.add(pair.server(), std::move(spec), false, 1);
  // 20 events over ~200 ms: at most about three writes (the first at once, then one an interval).
  for (int i = 1; i <= 20; ++i) {
    log.append(EventType::sample, "{}");
    log.mark_stored(static_cast<std::uint64_t>(i));
    std::this_thread::sleep_for(10ms);
  }
  log.close("{}", "{}");
  log.mark_stored(22);
  const std::string got = read_until(pair.client(), [](const std::string& t) { return contains(t, "0\r\n\r\n"); }, 5s);
  // Chunks: count the chunk-size lines (each chunk starts with "<hex>\r\nid: ").
  std::size_t chunks = 0;
  for (std::size_t at = got.find("\r\nid: "); at != std::string::npos; at = got.find("\r\nid: ", at + 1)) {
    // a chunk's head ends in \r\n just before "id: "; inside a chunk events follow "\n\n"
    if (at == 0 || got[at - 1] != '\n') ++chunks;
  }
  CHECK(contains(got, "id: 22\nevent: done"));
  CHECK(chunks >= 2);
  CHECK(chunks <= 6);
  loop.stop();
}

TEST_CASE("StreamLoop: a subscriber that stops reading is dropped after the write timeout, the others unaffected") {
  EventLog log;
  StreamLoop loop(300ms, nullptr);
  Pair stalled;
  Pair reading;
  const int small = 4096;
  ::setsockopt(stalled.server(), SOL_SOCKET, SO_SNDBUF, &small, sizeof small);
  ::setsockopt(stalled.client(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  auto stalled_hold = std::make_shared<int>(0);
  auto reading_hold = std::make_shared<int>(0);
  loop.add(stalled.server(), spec_of(log, stalled_hold), false, 1);
  loop.add(reading.server(), spec_of(log, reading_hold), false, 1);
  const std::string big(2000, 'x');
  // Events until the stalled stream is dropped (its hold released), then the end.
  const auto started = Clock::now();
  std::thread writer([&] {
    for (std::uint64_t i = 1; stalled_hold.use_count() > 1 && Clock::now() - started < 20s; ++i) {
      log.append(EventType::sample, "{\"x\":\"" + big + "\"}");
      log.mark_stored(i);
      std::this_thread::sleep_for(1ms);
    }
    log.close("{}", "{}");
    log.mark_stored(log.size());
  });
  const std::string got = read_until(reading.client(), [](const std::string& t) { return contains(t, "0\r\n\r\n"); }, 30s);
  writer.join();
  CHECK(stalled_hold.use_count() == 1);
  CHECK(Clock::now() - started >= 250ms);
  CHECK(contains(got, "event: done"));
  // The stalled one: what it can still read ends in EOF before the end of the log.
  bool closed = false;
  const std::string rest = read_until(stalled.client(), [](const std::string&) { return false; }, 10s, &closed);
  CHECK(closed);
  CHECK_FALSE(contains(rest, "event: done"));
  const auto deadline = Clock::now() + 5s;
  while (reading_hold.use_count() > 1 && Clock::now() < deadline) std::this_thread::sleep_for(5ms);
  CHECK(reading_hold.use_count() == 1);
  loop.stop();
}

TEST_CASE("StreamLoop: a client that closes ends its stream") {
  EventLog log;
  StreamLoop loop(2000ms, nullptr);
  auto token = std::make_shared<int>(0);
  Pair pair;
  loop.add(pair.server(), spec_of(log, token), false, 1);
  const auto deadline = Clock::now() + 5s;
  while (log.subscribers() == 0 && Clock::now() < deadline) std::this_thread::sleep_for(5ms);
  ::close(pair.fds[1]);
  pair.fds[1] = -1;
  while (loop.size() > 0 && Clock::now() < deadline) std::this_thread::sleep_for(5ms);
  CHECK(loop.size() == 0);
  CHECK(token.use_count() == 1);
  CHECK(log.subscribers() == 0);
  loop.stop();
}

TEST_CASE("StreamLoop: a long poll answers when its log closes, or at its deadline, with the length filled in") {
  EventLog log;
  std::atomic<int> reused{-1};
  StreamLoop loop(2000ms, [&](int socket, int) { reused = socket; });
  const std::string head = "HTTP/1.1 200 OK\r\nContent-Length: 1\r\nContent-Type: application/json\r\n\r\n";
  auto token = std::make_shared<int>(0);
  Pair closing;
  StreamSpec spec = spec_of(log, token);
  spec.until = Clock::now() + 30s;
  spec.answer = [&log] { return std::string(log.closed() ? "{\"status\":\"done\"}" : "{\"status\":\"running\"}"); };
  loop.add(closing.server(), spec, true, 1, head, "\r\nContent-Length: 1\r\n");
  std::this_thread::sleep_for(50ms);
  pollfd pfd{closing.client(), POLLIN, 0};
  CHECK(::poll(&pfd, 1, 0) == 0);  // nothing yet
  log.close("{}", "{}");
  std::string got = read_until(closing.client(), [](const std::string& t) { return contains(t, "}"); }, 5s);
  CHECK(got == "HTTP/1.1 200 OK\r\nContent-Length: 17\r\nContent-Type: application/json\r\n\r\n{\"status\":\"done\"}");
  auto deadline = Clock::now() + 5s;
  while (reused.load() < 0 && Clock::now() < deadline) std::this_thread::sleep_for(5ms);
  CHECK(reused.load() == closing.server());
  ::close(closing.server());

  EventLog open;
  Pair timing_out;
  spec = spec_of(open, token);
  spec.until = Clock::now() + 100ms;
  spec.answer = [] { return std::string("{\"status\":\"running\"}"); };
  const auto start = Clock::now();
  loop.add(timing_out.server(), spec, false, 1, head, "\r\nContent-Length: 1\r\n");
  bool closed = false;
  got = read_until(timing_out.client(), [](const std::string&) { return false; }, 5s, &closed);
  CHECK(closed);
  CHECK(Clock::now() - start >= 90ms);
  CHECK(contains(got, "Content-Length: 20\r\n"));
  CHECK(contains(got, "{\"status\":\"running\"}"));
  loop.stop();
}

TEST_CASE("StreamLoop: stop() ends every stream, and a stream added afterwards is closed at once") {
  EventLog log;
  auto token = std::make_shared<int>(0);
  std::vector<std::unique_ptr<Pair>> pairs;
  {
    StreamLoop loop(2000ms, nullptr);
    for (int i = 0; i < 50; ++i) {
      pairs.push_back(std::make_unique<Pair>());
      loop.add(pairs.back()->server(), spec_of(log, token), false, 1);
    }
    loop.stop();
    CHECK(token.use_count() == 1);
    CHECK(log.subscribers() == 0);
    Pair late;
    CHECK_FALSE(loop.add(late.server(), spec_of(log, token), false, 1));
    CHECK(token.use_count() == 1);
  }
  for (auto& pair : pairs) {
    bool closed = false;
    read_until(pair->client(), [](const std::string&) { return false; }, 2s, &closed);
    CHECK(closed);
  }
}
