#pragma once
// Tuning runs (private to cdnc_server):
//
//  - A fixed set of worker threads takes runs (and studies, QueuedWork) from one queue, first
//    come first served, and every run shares one TaskPool.
//  - A run has a status, an event log that its streams read, and a cancel flag the core checks.
//  - Every run is kept in the JobStore through the job table (job_table.hpp), whose writer
//    batches the changes, so the tuning threads never wait for a disk. Finished runs are served
//    from the store, and the oldest are dropped beyond --max-finished or --max-data-mb.

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <list>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cdnc/config.hpp"
#include "jobs/events.hpp"
#include "jobs/job_table.hpp"
#include "cdnc/server/server_config.hpp"
#include "cdnc/tuning/task_pool.hpp"
#include "cdnc/tuning/tuning.hpp"

namespace cdnc::server {

//! `interrupted`: the server stopped without a chance to finish the run (killed, crashed, power
//! cut); a run found queued or running in the store at start becomes interrupted.
enum class RunStatus { queued, running, done, failed, cancelled, interrupted };

const char* to_string(RunStatus status);
//! The status of this name, or nullopt.
std::optional<RunStatus> run_status_from(const std::string& name);
//! done, failed, cancelled and interrupted are final.
bool is_final(RunStatus status);

//! A run's status event: {"progress", "status"}.
std::string run_status_data(RunStatus status, double progress);

//! Recovery, for runs and studies alike: the stored documents of a job the previous process did
//! not finish, rewritten as interrupted (`status` in both, `finished` now and `error` in the
//! detail; the rest says what was last known). Returns the detail as it was stored.
nlohmann::json interrupt_documents(std::string& entry, std::string& detail, const char* error);

class JobStore;
struct RunRecord;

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
  std::vector<Warning> warnings;  ///< the reference's feasibility warnings, once it has started
};

class RunManager;

class Run : public TableEntry {
 public:
  Run(std::string id, Config config, double realtime_factor,
      std::optional<std::uint64_t> group = std::nullopt, std::string label = {});
  //! A finished run read back from the store: its documents and events as they were served.
  Run(const RunRecord& record, std::vector<std::string> events);
  ~Run();

  const std::string& id() const { return id_; }
  const Config& config() const { return config_; }
  ControllerKind kind() const { return config_.controller.kind; }
  //! The compare group the run belongs to (POST /api/compare), if any.
  std::optional<std::uint64_t> group() const { return group_; }
  //! The client's label (POST /api/runs `label`), "" if none; a stored run's is in its documents.
  const std::string& label() const { return label_; }
  double realtime_factor() const { return realtime_factor_; }
  const EventLog& events() const { return events_; }

  RunSnapshot snapshot() const;
  //! The tuning result, only once the run is done (null for a run read from the store).
  std::shared_ptr<const TuningResult> result() const;
  //! The result document and the CSV as served, once the run is done; nullopt otherwise.
  std::optional<std::string> result_document() const;
  std::optional<std::string> result_csv() const;
  //! The stored record of a run read back from the store (its summary and detail are served
  //! as stored); null for a run of this process.
  const RunRecord* stored() const { return stored_.get(); }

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
  const std::string label_;
  std::atomic<bool> cancel_{false};

  mutable std::mutex mutex_;
  std::condition_variable cancelled_; ///< wakes a pacing worker
  RunSnapshot state_;
  std::shared_ptr<const TuningResult> result_;
  int reported_percent_ = -1;
  EventLog events_;
  std::shared_ptr<const RunRecord> stored_;

  // The store writer's side (its thread only).
  std::uint64_t stored_events_ = 0; ///< events already in the store
  bool stored_result_ = false;      ///< result and CSV already in the store
};

//! How the API renders a run (api/views.cpp); the store keeps these documents.
struct RunViews {
  std::function<std::string(const Run&)> summary;
  std::function<std::string(const Run&)> detail;
};

//! One entry of a page of GET /api/runs: a run of this process, or a stored summary.
struct RunListing {
  std::shared_ptr<Run> live;
  std::string summary; ///< when `live` is null
};

//! The figures /metrics reports.
struct RunCounts {
  std::map<std::string, std::size_t> by_status; ///< every status, 0 included
  std::size_t queued = 0;
};

//! Wall times of the MPC solves of this process's runs (controller.kind mpc, one a sample):
//! /metrics' `cdnc_mpc_solve_seconds` histogram.
struct SolveTimes {
  //! Upper bounds [s] (+Inf is implied); a default solve takes about a millisecond.
  static constexpr std::array<double, 11> kBuckets = {0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005,
                                                      0.01,   0.025,   0.05,   0.1,   1};
  std::array<std::uint64_t, kBuckets.size()> counts{};  ///< per bucket, not cumulative
  std::uint64_t count = 0;
  double sum = 0;
  void observe(double seconds);
};

//! Work other than a run (a robustness study, study_manager.cpp) that waits in the runs' queue,
//! counts against --max-queued and takes one of the --max-runs worker slots while it runs, so
//! that studies and runs share the workers and the caps.
class QueuedWork {
 public:
  virtual ~QueuedWork() = default;
  //! Does the work on a run worker, with the tuning pool the runs share; returns once it is
  //! done or cancelled.
  virtual void execute(TaskPool& pool) = 0;
  //! Cancels it; begin_stop() calls it for queued and running work alike. Any thread.
  virtual void cancel() = 0;
};

//! POST /api/runs beyond ServerConfig::max_queued_runs.
class QueueFull : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

//! A submission after the server began to stop: a 503 the client may retry (elsewhere, or once
//! the service is back), not an internal error.
class ShuttingDown : public std::runtime_error {
 public:
  ShuttingDown() : std::runtime_error("the server is shutting down") {}
};

class RunManager {
 public:
  //! Takes the runs of `store` over: queued or running ones (the previous process did not
  //! finish them) become interrupted. Throws StoreError if the store fails meanwhile.
  RunManager(const ServerConfig& config, JobStore& store, RunViews views);
  ~RunManager();
  RunManager(const RunManager&) = delete;
  RunManager& operator=(const RunManager&) = delete;

  //! Queues a validated configuration. Throws QueueFull, or ShuttingDown once stopping.
  std::shared_ptr<Run> submit(const Config& config, double realtime_factor,
                              const std::string& label = {});
  //! Queues one run per configuration as a new group (ids 1, 2, …), all or none: QueueFull if
  //! the queue cannot take every one.
  std::vector<std::shared_ptr<Run>> submit_group(const std::vector<Config>& configs,
                                                 double realtime_factor,
                                                 const std::string& label = {});

  //! The run with this id, or null (unknown or dropped).
  std::shared_ptr<Run> find(const std::string& id) const;
  //! Up to `limit` runs with ids below `before` (0: from the newest), newest first.
  std::vector<RunListing> page(std::uint64_t before, std::size_t limit) const;
  //! Runs per status (in the store) and the queue's length.
  RunCounts counts() const;
  //! RK4 substeps integrated by the runs of this process.
  std::uint64_t substeps() const { return substeps_.load(); }
  //! Adds substeps integrated elsewhere (POST /api/simulate).
  void add_substeps(std::uint64_t n) { substeps_ += n; }
  //! The MPC solve times of the runs of this process so far.
  SolveTimes solve_times() const;
  //! Where the runs are kept ("memory" or the database file).
  std::string store_location() const;

  //! Cancels a queued or running run: its status is `cancelled` on return, its stream gets
  //! the final events at once, and a running worker stops at the core's next check (between
  //! samples or iterations). False if the run had already reached a final status.
  bool cancel(const std::shared_ptr<Run>& run);

  //! Cancels every run and stops taking new ones; returns at once.
  void begin_stop();
  //! begin_stop(), then waits for the workers and writes what the store does not have yet.
  void stop();

  //! Queues work beside the runs (first come, first served). Throws QueueFull, or ShuttingDown
  //! once stopping.
  void submit_work(std::shared_ptr<QueuedWork> work);
  //! Takes work out of the queue; false if a worker has it already (or it was not queued).
  bool withdraw(const std::shared_ptr<QueuedWork>& work);

  //! Called while the store is over --max-data-mb, before a run is dropped: drops something
  //! else (the oldest finished study) and returns true, or returns false if it has nothing.
  //! An empty function removes it; set_data_trimmer waits for a call in progress.
  void set_data_trimmer(std::function<bool()> trimmer);
  //! Applies --max-finished and --max-data-mb now (after another writer stored something).
  void trim_store() { enforce_retention(); }

  const ServerConfig& config() const { return config_; }

 private:
  std::vector<std::shared_ptr<Run>> submit_group_impl(const std::vector<Config>& configs,
                                                      double realtime_factor, bool grouped,
                                                      const std::string& label);
  void work();
  //! A worker's run, in three steps: start() (false if it was cancelled meanwhile), the core
  //! with observer_of()'s callbacks, finish() (the outcome or the error as its final status).
  void execute(const std::shared_ptr<Run>& run);
  bool start(const std::shared_ptr<Run>& run);
  //! The callbacks that publish the run's events and progress, paced by its realtime_factor.
  TuningObserver observer_of(const std::shared_ptr<Run>& run);
  void finish(const std::shared_ptr<Run>& run, std::shared_ptr<TuningResult> result,
              const std::string& error);
  //! The table's hooks: how a run is written to the store and read back.
  JobTable<Run>::Hooks table_hooks();
  //! Drops the oldest finished runs beyond the limits.
  void enforce_retention();
  void recover();

  const ServerConfig config_;
  JobStore& store_;
  const RunViews views_;
  TaskPool pool_;
  std::atomic<std::uint64_t> substeps_{0};
  mutable std::mutex solve_times_mutex_;
  SolveTimes solve_times_;

  mutable std::mutex mutex_;
  std::condition_variable queued_;
  //! A run, or other work (a study).
  struct QueueEntry {
    std::shared_ptr<Run> run;
    std::shared_ptr<QueuedWork> work;
  };
  std::deque<QueueEntry> queue_;
  //! Paced runs (realtime_factor > 0) run on threads of their own, not on the --max-runs
  //! workers: they sleep between samples, and a worker they held would hold up every run
  //! queued behind them (two 0.2x viewers would block a one-iteration script run for minutes).
  struct PacedThread {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> ended;
  };
  std::list<PacedThread> paced_;
  std::size_t paced_running_ = 0;
  //! How many paced runs execute at once: max(8, 4 × --max-runs); more wait in the queue.
  std::size_t paced_slots() const;
  static bool paced_entry(const QueueEntry& entry);
  std::deque<QueueEntry>::iterator next_entry_locked();
  void start_paced_locked(std::shared_ptr<Run> run);
  std::vector<std::shared_ptr<QueuedWork>> running_work_; ///< work a worker has taken
  std::mutex trimmer_mutex_;
  std::function<bool()> trimmer_;
  std::uint64_t next_group_ = 1;
  bool stopping_ = false;
  std::vector<std::thread> workers_;

  JobTable<Run> table_;  ///< last: its writer stops (writing what is left) before the rest goes
};

}  // namespace cdnc::server
