// Capacity: a thousand live event streams, a thousand idle or half-sent connections, the cap on
// streams, and a subscriber that stops reading. Each test opens its sockets from one thread
// with poll(), closes them all and stops its server; figures are printed for the README.
#include <doctest/doctest.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <fstream>
#include <thread>

#include "server_process.hpp"

using namespace endpoint;

namespace {

//! Sockets held open, closed by the destructor.
struct Sockets {
  std::vector<int> fds;
  ~Sockets() {
    for (int fd : fds) ::close(fd);
  }
};

//! Drains every socket of `fds` on a thread of its own until stopped; counts what arrived.
class Drainer {
 public:
  explicit Drainer(const std::vector<int>& fds)
      : fds_(fds), received_(fds.size()), tails_(fds.size()), closed_(fds.size()) {
    thread_ = std::thread([this] { run(); });
  }
  ~Drainer() { stop(); }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  //! Sockets whose first bytes, or last ones, contain `text`.
  std::size_t containing(const std::string& text) {
    std::lock_guard lock(mutex_);
    std::size_t n = 0;
    for (std::size_t i = 0; i < received_.size(); ++i) {
      n += received_[i].find(text) != std::string::npos || tails_[i].find(text) != std::string::npos;
    }
    return n;
  }
  std::size_t closed() {
    std::lock_guard lock(mutex_);
    std::size_t n = 0;
    for (bool c : closed_) n += c;
    return n;
  }

 private:
  void run() {
    std::vector<pollfd> pfds;
    for (int fd : fds_) pfds.push_back({fd, POLLIN, 0});
    char buffer[16384];
    while (!stop_) {
      if (::poll(pfds.data(), pfds.size(), 50) <= 0) continue;
      std::lock_guard lock(mutex_);
      for (std::size_t i = 0; i < pfds.size(); ++i) {
        if (!(pfds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
        const ssize_t n = ::recv(pfds[i].fd, buffer, sizeof buffer, MSG_DONTWAIT);
        if (n > 0) {
          // Keep the head and the first events only: enough to check, bounded in memory.
          if (received_[i].size() < 4096) received_[i].append(buffer, static_cast<std::size_t>(n));
          // …and the last ones: how a stream ended.
          tails_[i].append(buffer, static_cast<std::size_t>(n));
          if (tails_[i].size() > 8192) tails_[i].erase(0, tails_[i].size() - 4096);
        } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
          closed_[i] = true;
          pfds[i].fd = -1;  // poll ignores it from now on
        }
      }
    }
  }

  std::vector<int> fds_;
  std::mutex mutex_;
  std::vector<std::string> received_;
  std::vector<std::string> tails_;
  std::vector<bool> closed_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

//! Waits until `done()` or `timeout`.
template <class Done>
bool eventually(Done done, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return done();
}

//! 100 requests: 60 health checks and 40 short API requests (list, config, one run), each on a
//! new connection; their latencies [ms].
std::vector<double> short_request_latencies(int port, const std::string& run_id) {
  std::vector<double> all = request_latencies(port, "/api/health", 60);
  for (const std::string& path : std::vector<std::string>{"/api/runs", "/api/config", "/api/runs/" + run_id}) {
    const auto more = request_latencies(port, path, path == "/api/runs" ? 14 : 13);
    all.insert(all.end(), more.begin(), more.end());
  }
  return all;
}

int stream_count() { return sanitized_build() ? 300 : 1000; }

//! Seconds since the epoch of the server's "2026-12-13T18:48:01.123Z".
double iso_seconds(const json& text) {
  std::tm tm{};
  int millis = 0;
  if (!text.is_string() ||
      std::sscanf(text.get<std::string>().c_str(), "%d-%d-%dT%d:%d:%d.%dZ", &tm.tm_year, &tm.tm_mon,
                  &tm.tm_mday, &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &millis) != 7) {
    return NAN;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return static_cast<double>(timegm(&tm)) + millis / 1000.0;
}

}  // namespace

TEST_CASE("with 1000 live event streams open, short requests answer within 250 ms and the next stream gets 503") {
  REQUIRE(raise_open_file_limit() > 2200);
  const int streams = stream_count();
  ServerProcess server({"--max-streams", std::to_string(streams)});
  auto client = server.client();
  // A paced run that lasts longer than the test: ten sample events a second to every stream.
  json paced = long_paced();
  const std::string id = start_run(*client, paced);
  const long rss_before = server.rss_kib();

  Sockets sockets;
  const std::string request = "GET /api/runs/" + id + "/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  for (int i = 0; i < streams; ++i) {
    const int fd = connect_raw(server.port());
    REQUIRE(fd >= 0);
    sockets.fds.push_back(fd);
    REQUIRE(send_all(fd, request));
  }
  Drainer drainer(sockets.fds);
  // Every stream answered and live: a sample event arrived on each.
  CHECK(eventually([&] { return drainer.containing("event: sample") == static_cast<std::size_t>(streams); },
                   timing_asserted() ? 30s : 120s));
  CHECK(drainer.containing("HTTP/1.1 200") == static_cast<std::size_t>(streams));
  const long rss_held = server.rss_kib();

  const std::vector<double> latencies = short_request_latencies(server.port(), id);
  CHECK(latencies.size() == 100);
  const double p99 = percentile(latencies, 99);
  const double p50 = percentile(latencies, 50);
  CHECK_TIMING(p99 < latency_budget_ms(), "p99 " << p99 << " ms");

  // One stream more than the cap: 503 with Retry-After, at once.
  const auto start = Clock::now();
  auto refused = server.client(timing_asserted() ? 2s : 30s)->Get("/api/runs/" + id + "/events");
  const double refused_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  REQUIRE(refused);
  CHECK(refused->status == 503);
  CHECK(refused->has_header("Retry-After"));
  CHECK(body_json(refused)["error"].get<std::string>().find("event streams") != std::string::npos);
  CHECK_TIMING(refused_ms < latency_budget_ms(), "refused in " << refused_ms << " ms");
  CHECK(drainer.closed() == 0);  // the streams held are unaffected

  std::printf("[capacity] %d live event streams held: short requests p50 %.1f ms, p99 %.1f ms; "
              "stream %d refused with 503 in %.1f ms; server RSS %ld KiB before, %ld KiB with the "
              "streams: %.1f KiB per open stream\n",
              streams, p50, p99, streams + 1, refused_ms, rss_before, rss_held,
              static_cast<double>(rss_held - rss_before) / streams);
  std::fflush(stdout);

  // Closing the streams frees their slots: a new stream is accepted again.
  drainer.stop();
  for (int fd : sockets.fds) ::close(fd);
  sockets.fds.clear();
  CHECK(eventually([&] {
    auto again = server.client(2s)->Get("/api/runs/" + id);
    return again && again->status == 200;
  }, 5s));
  CHECK(eventually([&] {
    const SseStream stream = read_events(server.port(), id, {}, 1);
    return stream.status == 200;
  }, 10s));
  client->Delete("/api/runs/" + id);
}

TEST_CASE("with 1000 idle and half-sent connections held, health answers within 250 ms and they are dropped after the read timeout") {
  REQUIRE(raise_open_file_limit() > 2200);
  const int count = stream_count();
  ServerProcess server({"--read-timeout", "3"});
  const long rss_before = server.rss_kib();
  Sockets sockets;
  const auto opened = Clock::now();
  for (int i = 0; i < count; ++i) {
    const int fd = connect_raw(server.port());
    REQUIRE(fd >= 0);
    sockets.fds.push_back(fd);
    // Half of them send part of a request and wait; the others send nothing.
    if (i % 2) REQUIRE(send_all(fd, "POST /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Len"));
  }
  std::this_thread::sleep_for(100ms);
  const long rss_held = server.rss_kib();
  const std::vector<double> latencies = request_latencies(server.port(), "/api/health", 100);
  const double held_for = std::chrono::duration<double>(Clock::now() - opened).count();
  CHECK(latencies.size() == 100);
  const double p99 = percentile(latencies, 99);
  CHECK_TIMING(p99 < latency_budget_ms(), "p99 " << p99 << " ms");
  // Measured while every connection was still held (the read timeout is 3 s).
  CHECK_TIMING(held_for < 2.5, "measured " << held_for << " s after opening");

  Drainer drainer(sockets.fds);
  CHECK(eventually([&] { return drainer.closed() == static_cast<std::size_t>(count); }, timing_asserted() ? 8s : 60s));
  const double dropped_after = std::chrono::duration<double>(Clock::now() - opened).count();
  CHECK(dropped_after >= 2.5);
  CHECK(drainer.containing("HTTP/1.1 408") == static_cast<std::size_t>(count / 2));
  std::printf("[capacity] %d idle or half-sent connections held: health p50 %.1f ms, p99 %.1f ms; "
              "server RSS %ld KiB before, %ld KiB with them; all dropped %.1f s after opening "
              "(read timeout 3 s)\n",
              count, percentile(latencies, 50), p99, rss_before, rss_held, dropped_after);
  std::fflush(stdout);
  CHECK(server.client()->Get("/api/health")->status == 200);
}

TEST_CASE("a subscriber that stops reading is dropped after the write timeout without slowing the run or the others") {
  ServerProcess server({"--write-timeout", "2"});
  auto client = server.client();
  // 40000 sample events, about 18 MB: far more than the socket buffers of a stalled reader
  // hold (they grew to 7 MB here), paced over 4 s.
  const json big = {{"trajectory", {{"duration", 4000.0}}},
                    {"sample_time", 0.1},
                    {"substeps", 1},
                    {"pso", {{"particles", 1}, {"iterations", 1}}},
                    {"tuning", {{"mode", "offline"}}},
                    {"realtime_factor", 1000}};
  auto run_seconds = [&](const std::string& id) {
    const json run = body_json(client->Get("/api/runs/" + id));
    CHECK(run["status"] == "done");
    return iso_seconds(run["finished"]) - iso_seconds(run["started"]);
  };

  // The same run with one reading subscriber only: how long it takes on this machine now.
  const std::string control = start_run(*client, big);
  const SseStream control_reader = read_events(server.port(), control);
  CHECK(control_reader.saw_done);
  const double control_seconds = run_seconds(control);

  const std::string id = start_run(*client, big);
  // The stalled subscriber: a 4 KiB receive window, and it never reads.
  const int stalled = connect_raw(server.port(), 4096);
  REQUIRE(stalled >= 0);
  REQUIRE(send_all(stalled, "GET /api/runs/" + id + "/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
  // A reading subscriber alongside it gets every event.
  const auto start = Clock::now();
  const SseStream reader = read_events(server.port(), id);
  const double reader_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  CHECK(reader.status == 200);
  CHECK(reader.saw_done);
  CHECK(reader.events.size() > 40000);
  // The run kept its pace: no slower than without the stalled subscriber (plus scheduling
  // noise), and never waiting out the stalled socket's write timeout.
  const double stalled_run_seconds = run_seconds(id);
  CHECK(stalled_run_seconds >= 3.9);
  CHECK_TIMING(stalled_run_seconds < control_seconds * 1.3 + 0.8,  // waiting out 2 s would not
               "with a stalled subscriber " << stalled_run_seconds << " s, without " << control_seconds << " s");

  // By now the stalled subscriber has been dropped: what it can still read ends in EOF, and
  // the final event never reached it.
  bool closed = false;
  const std::string got = read_until_close(stalled, 10s, &closed);
  ::close(stalled);
  CHECK(closed);
  CHECK(got.rfind("HTTP/1.1 200", 0) == 0);
  CHECK(got.find("event: done") == std::string::npos);
  std::printf("[capacity] stalled subscriber dropped; the run took %.2f s with it, %.2f s without "
              "(4 s of paced samples); the reading subscriber got %zu events in %.2f s; the "
              "stalled one had %zu bytes buffered\n",
              stalled_run_seconds, control_seconds, reader.events.size(), reader_seconds, got.size());
  std::fflush(stdout);
}

namespace {

//! The server's thread count (/proc/PID/status).
long server_threads(const ServerProcess& server) {
  std::ifstream in("/proc/" + std::to_string(server.pid()) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Threads:", 0) == 0) return std::stol(line.substr(8));
  }
  return -1;
}

}  // namespace

TEST_CASE("streams and long polls hold no thread each: 300 of them beside --http-threads 8, health answers, and each ends as it should") {
  REQUIRE(raise_open_file_limit() > 1000);
  const int streams = 150;
  const int polls = 150;
  ServerProcess server({"--http-threads", "8", "--max-streams", std::to_string(streams + polls)});
  auto client = server.client();
  const std::string id = start_run(*client, long_paced());
  const long threads_before = server_threads(server);

  Sockets sockets;
  for (int i = 0; i < streams + polls; ++i) {
    const int fd = connect_raw(server.port());
    REQUIRE(fd >= 0);
    sockets.fds.push_back(fd);
    const std::string path = i < streams ? "/api/runs/" + id + "/events" : "/api/runs/" + id + "?wait=30";
    REQUIRE(send_all(fd, "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
  }
  Drainer drainer(sockets.fds);
  CHECK(eventually([&] { return drainer.containing("event: sample") == static_cast<std::size_t>(streams); },
                   timing_asserted() ? 30s : 120s));
  // Every slot is taken (streams and polls alike): the next is refused at once.
  CHECK(eventually([&] {
    auto refused = server.client(5s)->Get("/api/runs/" + id + "/events");
    return refused && refused->status == 503;
  }, 10s));
  // No thread per stream or poll: at most the 8 workers beyond what the idle server had.
  const long threads_held = server_threads(server);
  CHECK(threads_held <= threads_before + 8 + 2);
  const std::vector<double> latencies = request_latencies(server.port(), "/api/health", 50);
  CHECK(latencies.size() == 50);
  CHECK_TIMING(percentile(latencies, 99) < latency_budget_ms(), "p99 " << percentile(latencies, 99) << " ms");
  CHECK(drainer.containing("Content-Length") == 0);  // no poll has answered yet

  // Cancelling the run ends both: each stream with done and its last chunk, each poll with the
  // cancelled document, its Content-Length filled in.
  client->Delete("/api/runs/" + id);
  CHECK(eventually([&] { return drainer.containing("event: done") == static_cast<std::size_t>(streams); }, 20s));
  CHECK(eventually([&] { return drainer.containing("\"status\":\"cancelled\"") == static_cast<std::size_t>(streams + polls); }, 20s));
  CHECK(drainer.containing("0\r\n\r\n") >= static_cast<std::size_t>(streams));
  CHECK(drainer.containing("Content-Length: ") == static_cast<std::size_t>(polls));
  CHECK(drainer.closed() == 0);  // the connections stay open for their next request
  std::printf("[capacity] %d event streams and %d long polls held with --http-threads 8: %ld server "
              "threads (%ld before), health p99 %.1f ms\n",
              streams, polls, threads_held, threads_before, percentile(latencies, 99));
  std::fflush(stdout);
}
