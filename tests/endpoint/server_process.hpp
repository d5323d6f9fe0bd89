#pragma once
// Starts the real cdnc-server binary on a free loopback port and talks HTTP and SSE to it.

#include <doctest/doctest.h>
#include <httplib.h>
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace endpoint {

using nlohmann::json;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

//! One cdnc-server process with its own temporary web root and log file. The destructor stops
//! whatever is still running (SIGTERM, then SIGKILL), so every test stops what it starts.
//! Whenever the process has ended, its log and exit status are checked for sanitizer reports:
//! a report fails the test that started the server.
class ServerProcess {
 public:
  //! `args` are appended to `--host 127.0.0.1 --port 0 --web-root <tmp> --keep-alive 0.2
  //! --data-dir ""` (a later flag wins).
  explicit ServerProcess(const std::vector<std::string>& args = {});
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  int port() const { return port_; }
  std::unique_ptr<httplib::Client> client(std::chrono::milliseconds read_timeout = 10s) const;

  //! Sends `signal` and waits for the exit; how long it took, or nullopt (then SIGKILL) if
  //! it took longer than `timeout`.
  std::optional<std::chrono::milliseconds> stop(int signal, std::chrono::milliseconds timeout);
  bool running() const { return pid_ > 0; }
  //! The wait status of the exited process.
  int exit_status() const { return exit_status_; }

  std::string log() const;
  const std::string& dir() const { return dir_; }
  pid_t pid() const { return pid_; }
  //! Resident memory of the process [KiB], from /proc; 0 if unknown.
  long rss_kib() const;

 private:
  //! Fails the current test if the log holds a sanitizer report or the exit status is one of
  //! the sanitizer exit codes (scripts/test.sh: 86 ASan, 87 UBSan, 88 TSan, 89 LSan; and the
  //! runtimes' defaults 23 and 66).
  void check_sanitizer_report() const;

  std::string dir_;
  std::string log_path_;
  pid_t pid_ = -1;
  int port_ = 0;
  int exit_status_ = -1;
  mutable bool checked_ = false;  ///< the exited process's report check ran
};

struct SseEvent {
  std::uint64_t id = 0;
  std::string event;
  json data;
  std::string raw;  ///< the data line's text, as sent
  Clock::time_point received;
};

struct SseStream {
  int status = 0;                   ///< HTTP status (0: no response)
  std::string content_type;
  std::vector<SseEvent> events;
  std::string text;                 ///< the body, byte for byte (up to the last event read)
  int deliveries = 0;               ///< reads of the body that completed at least one event
  int keep_alive_comments = 0;
  bool saw_done = false;
  bool malformed = false;           ///< a block that is not id/event/data
};

//! Reads /api/runs/{id}/events until the server closes it, or disconnects after `stop_after`
//! events.
SseStream read_events(int port, const std::string& run_id, const httplib::Headers& headers = {},
                      std::size_t stop_after = SIZE_MAX, const std::string& query = "");

//! Finds a sanitizer report ("ERROR: AddressSanitizer", "runtime error:", …) in a log; the
//! report's first lines, or empty.
std::string find_sanitizer_report(const std::string& log);

//! True when this build runs under a sanitizer (CDNC_SANITIZE set in CMake, or the compiler's
//! own macros): test sizes are scaled down there.
bool sanitized_build();

//! Whether promises of time and rate (latencies, paces, probes a second) are asserted: in the
//! normal build, with margins that hold while another job uses the second core; not under a
//! sanitizer, whose builds run several times slower and check behaviour only (every event
//! arrives, the stream beyond the cap gets 503, no request fails).
bool timing_asserted();

//! The latency a timing check allows [ms]: the service's promise, 250.
double latency_budget_ms();

//! CHECK_MESSAGE(condition, message) where timing_asserted(); elsewhere the figure is only
//! reported, so that a sanitizer's log still shows it.
#define CHECK_TIMING(condition, message)                                                \
  do {                                                                                  \
    if (timing_asserted()) {                                                            \
      CHECK_MESSAGE(condition, message);                                                \
    } else {                                                                            \
      MESSAGE("not asserted under a sanitizer: " #condition "; " << message);           \
    }                                                                                   \
  } while (false)

//! Raises this process's soft RLIMIT_NOFILE to the hard limit; returns the new soft limit.
long raise_open_file_limit();

//! A blocking TCP connection to 127.0.0.1:port (-1 on failure). `receive_buffer` > 0 sets
//! SO_RCVBUF before connecting (a small window for a client that will stop reading).
int connect_raw(int port, int receive_buffer = 0);
//! Sends all of `data`; false on error.
bool send_all(int fd, const std::string& data);
//! Reads until the peer closes or `timeout` passes; `closed` says which.
std::string read_until_close(int fd, std::chrono::milliseconds timeout, bool* closed = nullptr);

//! Milliseconds of `count` GET `path` requests, each on a new connection (nothing if any
//! fails: the test then sees fewer than `count`).
std::vector<double> request_latencies(int port, const std::string& path, int count);
//! The nearest-rank percentile p ∈ (0, 100] of `values`.
double percentile(std::vector<double> values, double p);

//! The body as JSON (null if it is not JSON).
json body_json(const httplib::Result& result);

//! POST /api/runs; returns the new id (and CHECKs 201).
std::string start_run(httplib::Client& client, const json& body);

//! Polls GET /api/runs/{id} until its status is in `wanted`; returns the last status seen.
std::string wait_for_status(httplib::Client& client, const std::string& id,
                            const std::set<std::string>& wanted,
                            std::chrono::milliseconds timeout = 10s);

//! Small tuning jobs, quick on two cores.
json offline_small();  ///< 20 samples (2 s at Ts 0.1), 4 particles, 3 iterations
json online_small();   ///< 10 samples, 3 particles, 2 iterations, horizon 3
json long_paced();     ///< 600 samples paced at real time: a minute, unless cancelled
//! An offline tuning of minutes at full speed, cancelled within milliseconds: what holds one of
//! the --max-runs workers (a paced run has a slot of its own and holds none).
json long_busy();

}  // namespace endpoint
