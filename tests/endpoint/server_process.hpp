#pragma once
// Starts the real cdnc-server binary on a free loopback port and talks HTTP and SSE to it.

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

//! One cdnc-server process with its own temporary web root and log file. The destructor kills
//! whatever is still running, so every test stops what it starts.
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

 private:
  std::string dir_;
  std::string log_path_;
  pid_t pid_ = -1;
  int port_ = 0;
  int exit_status_ = -1;
};

struct SseEvent {
  std::uint64_t id = 0;
  std::string event;
  json data;
  Clock::time_point received;
};

struct SseStream {
  int status = 0;                   ///< HTTP status (0: no response)
  std::string content_type;
  std::vector<SseEvent> events;
  int keep_alive_comments = 0;
  bool saw_done = false;
  bool malformed = false;           ///< a block that is not id/event/data
};

//! Reads /api/runs/{id}/events until the server closes it, or disconnects after `stop_after`
//! events.
SseStream read_events(int port, const std::string& run_id, const httplib::Headers& headers = {},
                      std::size_t stop_after = SIZE_MAX, const std::string& query = "");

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

}  // namespace endpoint
