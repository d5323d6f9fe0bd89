#pragma once
// Tuning runs on a fixed set of worker threads: a queue, a status per run, an event log per run,
// cancellation through the core's atomic flag, and a cap on the finished runs kept.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/server/events.hpp"
#include "cdnc/server/server_config.hpp"
#include "cdnc/tuning.hpp"

namespace cdnc::server {

enum class RunStatus { queued, running, done, failed, cancelled };

const char* to_string(RunStatus status);
//! done, failed and cancelled are final.
bool is_final(RunStatus status);

//! realtime_factor: 0 (as fast as possible) or a finite factor ≤ kMaxRealtimeFactor, and the
//! paced run may last at most kMaxPacedSeconds of wall time.
inline constexpr double kMaxRealtimeFactor = 1000.0;
inline constexpr double kMaxPacedSeconds = 600.0;
//! Throws ConfigError (field `realtime_factor`) for a factor out of range.
void validate_realtime_factor(double factor, const Config& config);

//! A consistent copy of a run's state.
struct RunSnapshot {
  std::string id;
  RunStatus status = RunStatus::queued;
  double progress = 0;  ///< [0, 1]
  std::chrono::system_clock::time_point created, started, finished; ///< started/finished: 0 if not yet
  std::optional<double> mse;      ///< once done
  std::optional<Weights> weights; ///< once done
  std::optional<Metrics> metrics; ///< once done
  std::optional<Outcome> outcome; ///< once done or cancelled by the core
  std::string error;              ///< why it failed
};

class RunManager;

class Run {
 public:
  Run(std::string id, Config config, double realtime_factor,
      std::optional<std::uint64_t> group = std::nullopt);

  const std::string& id() const { return id_; }
  const Config& config() const { return config_; }
  ControllerKind kind() const { return config_.controller.kind; }
  //! The compare group the run belongs to (POST /api/compare), if any.
  std::optional<std::uint64_t> group() const { return group_; }
  double realtime_factor() const { return realtime_factor_; }
  const EventLog& events() const { return events_; }

  RunSnapshot snapshot() const;
  //! The tuning result, only once the run is done.
  std::shared_ptr<const TuningResult> result() const;

 private:
  friend class RunManager;

  //! Appends an event unless the run has reached a final status (caller holds mutex_).
  void publish_locked(EventType type, const std::string& data);
  void publish_status_locked();
  //! Sets a final status, publishes it and closes the log (caller holds mutex_).
  void finish_locked(RunStatus status);

  const std::string id_;
  const Config config_;
  const double realtime_factor_;
  const std::optional<std::uint64_t> group_;
  std::atomic<bool> cancel_{false};

  mutable std::mutex mutex_;
  std::condition_variable cancelled_; ///< wakes a pacing worker
  RunSnapshot state_;
  std::shared_ptr<const TuningResult> result_;
  int reported_percent_ = -1;
  EventLog events_;
};

//! POST /api/runs beyond ServerConfig::max_queued_runs.
class QueueFull : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RunManager {
 public:
  explicit RunManager(const ServerConfig& config);
  ~RunManager();
  RunManager(const RunManager&) = delete;
  RunManager& operator=(const RunManager&) = delete;

  //! Queues a validated configuration. Throws QueueFull, or std::runtime_error once stopping.
  std::shared_ptr<Run> submit(const Config& config, double realtime_factor);
  //! Queues one run per configuration as a new group (ids 1, 2, …), all or none: QueueFull if
  //! the queue cannot take every one.
  std::vector<std::shared_ptr<Run>> submit_group(const std::vector<Config>& configs,
                                                 double realtime_factor);

  //! The run with this id, or null (unknown or dropped).
  std::shared_ptr<Run> find(const std::string& id) const;
  //! Every run kept, newest first.
  std::vector<std::shared_ptr<Run>> list() const;

  //! Cancels a queued or running run: its status is `cancelled` on return, its stream gets
  //! the final events at once, and a running worker stops at the core's next check (between
  //! samples or iterations). False if the run had already reached a final status.
  bool cancel(const std::shared_ptr<Run>& run);

  //! Cancels every run and stops taking new ones; returns at once.
  void begin_stop();
  //! begin_stop(), then waits for the workers.
  void stop();

  const ServerConfig& config() const { return config_; }

 private:
  std::vector<std::shared_ptr<Run>> submit_group_impl(const std::vector<Config>& configs,
                                                      double realtime_factor, bool grouped);
  void work();
  void execute(const std::shared_ptr<Run>& run);
  void drop_old_runs();

  const ServerConfig config_;
  mutable std::mutex mutex_;
  std::condition_variable queued_;
  std::deque<std::shared_ptr<Run>> queue_;
  std::map<std::uint64_t, std::shared_ptr<Run>> runs_; ///< by id, i.e. oldest first
  std::uint64_t next_id_ = 1;
  std::uint64_t next_group_ = 1;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace cdnc::server
