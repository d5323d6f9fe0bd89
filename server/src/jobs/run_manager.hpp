#pragma once
// Tuning runs and the workers every job shares (private to cdnc_server):
//
//  - A fixed set of worker threads takes QueuedWork (runs, studies, optimiser comparisons) from
//    one queue, first come first served, and all of it shares one TaskPool. A submission takes
//    its places in the queue under the lock that checks --max-queued, is stored, and only then
//    queued (submit_jobs). POST /api/simulate leases a worker slot (take_slot).
//  - A run is a Job (job.hpp): a status, an event log that its streams read, and a cancel flag
//    the core checks; its execution is its own (run_execution.cpp).
//  - Runs and studies are kept in the JobStore through the one job table (job_table.hpp), whose
//    writer batches the changes, so the tuning threads never wait for a disk. Finished jobs are
//    served from the store, and the oldest are dropped beyond --max-finished or --max-data-mb.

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
#include "jobs/job.hpp"
#include "jobs/job_table.hpp"
#include "cdnc/server/server_config.hpp"
#include "cdnc/tuning/task_pool.hpp"
#include "cdnc/tuning/tuning.hpp"

namespace cdnc::server {

//! A run's status event: {"progress", "status"}.
std::string run_status_data(JobStatus status, double progress);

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
  JobStatus status = JobStatus::queued;
  double progress = 0;  ///< [0, 1]
  std::chrono::system_clock::time_point created, started, finished; ///< started/finished: 0 if not yet
  std::optional<double> mse;      ///< once done
  std::optional<Weights> weights; ///< once done
  std::optional<Metrics> metrics; ///< once done
  std::optional<Outcome> outcome; ///< once done or cancelled by the core
  std::string error;              ///< why it failed
  std::vector<Warning> warnings;  ///< the reference's feasibility warnings, once it has started
};

struct RunViews;
struct SolveTimes;

//! What the runs of this process add up to (/metrics): kept by the manager, added to by each
//! run's execution.
struct RunFigures {
  std::atomic<std::uint64_t> substeps{0};  ///< RK4 substeps integrated
  mutable std::mutex solve_times_mutex;
  std::unique_ptr<SolveTimes> solve_times;  ///< of the MPC solves
  RunFigures();
  ~RunFigures();
  void observe_solve(double seconds);
};

class Run final : public Job {
 public:
  //! A run of this process: `views` render its stored documents, `figures` gather its counts
  //! (both outlive it).
  Run(std::uint64_t number, Config config, double realtime_factor, std::optional<std::uint64_t> group,
      std::string label, const RunViews& views, RunFigures& figures);
  //! A finished run read back from the store: its documents and events as they were served.
  Run(const RunRecord& record, std::vector<std::string> events);
  ~Run() override;

  const Config& config() const { return config_; }
  ControllerKind kind() const { return config_.controller.kind; }
  //! The compare group the run belongs to (POST /api/compare), if any.
  std::optional<std::uint64_t> group() const { return group_; }
  //! The client's label (POST /api/runs `label`), "" if none; a stored run's is in its documents.
  const std::string& label() const { return label_; }
  double realtime_factor() const { return realtime_factor_; }

  RunSnapshot snapshot() const;
  //! The tuning result, only once the run is done (null for a run read from the store).
  std::shared_ptr<const TuningResult> result() const;
  //! The result document and the CSV as served, once the run is done; nullopt otherwise.
  std::optional<std::string> result_document() const;
  std::optional<std::string> result_csv() const;
  //! The stored record of a run read back from the store (its summary and detail are served
  //! as stored); null for a run of this process.
  const RunRecord* stored() const { return stored_.get(); }

  // QueuedWork: the run on a worker (run_execution.cpp), in three steps: start() (false if it
  // was cancelled meanwhile), the core with observer()'s callbacks, finish() (the outcome or
  // the error as its final status).
  void execute(TaskPool& pool) override;
  bool paced() const override { return realtime_factor_ > 0; }

  // Job: the store writer's side.
  bool add_changes(WriteBatch& batch) override;
  void stored(const WriteBatch& batch) override;

 private:
  JobStatus status_locked() const override { return state_.status; }
  void finish_locked(JobStatus status) override;
  //! Appends an event unless the run has reached a final status (caller holds mutex_).
  void publish_locked(EventType type, const std::string& data);
  void publish_status_locked();
  //! Progress goes out as a status event at every whole percent (caller holds mutex_).
  void report_progress_locked(double progress);
  bool start();
  TuningObserver observer();
  void finish(std::shared_ptr<TuningResult> result, const std::string& error);

  const Config config_;
  const double realtime_factor_;
  const std::optional<std::uint64_t> group_;
  const std::string label_;
  const RunViews* const views_ = nullptr;  ///< null for a run read from the store
  RunFigures* const figures_ = nullptr;

  RunSnapshot state_;
  std::shared_ptr<const TuningResult> result_;
  int reported_percent_ = -1;
  std::shared_ptr<const RunRecord> stored_;

  // The store writer's side (its thread only).
  std::uint64_t stored_events_ = 0; ///< events already in the store
  bool stored_result_ = false;      ///< result and CSV already in the store
  std::size_t batch_index_ = 0;     ///< its entry in the batch being written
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

//! POST /api/runs (or /api/studies, /api/optimizers) beyond ServerConfig::max_queued_jobs.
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

//! The workers and their one queue of jobs (runs, studies) and other work (comparisons), and
//! the one job table that keeps runs and studies in the store.
class RunManager {
 public:
  //! Takes the runs and studies of `store` over (JobTable::recover): queued or running ones (the
  //! previous process did not finish them) become interrupted. Throws StoreError if the store
  //! fails meanwhile.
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
  //! Queues `count` jobs of `kind` made by make(number) (a shared_ptr to the job), in the order
  //! every job follows: their places in the queue are reserved under the lock that checks
  //! --max-queued, they are stored (their ids taken for good), and only then queued. Throws
  //! QueueFull, ShuttingDown once stopping, or StoreError (the jobs end cancelled).
  template <class Make>
  auto submit_jobs(JobKind kind, std::size_t count, Make&& make) {
    using Ptr = decltype(make(std::uint64_t{}));
    std::vector<Ptr> jobs;
    {
      std::lock_guard lock(mutex_);
      reserve_locked(count, kind == JobKind::run);
      for (std::size_t i = 0; i < count; ++i) {
        jobs.push_back(table_.add(kind, [&](std::uint64_t number) { return make(number); }));
      }
    }
    std::vector<std::shared_ptr<QueuedWork>> work(jobs.begin(), jobs.end());
    std::vector<std::shared_ptr<Job>> stored(jobs.begin(), jobs.end());
    enqueue_stored(stored, work);
    return jobs;
  }

  //! The run with this id, or null (unknown or dropped).
  std::shared_ptr<Run> find(const std::string& id) const;
  //! Up to `limit` runs with ids below `before` (0: from the newest), newest first.
  std::vector<RunListing> page(std::uint64_t before, std::size_t limit) const;
  //! Runs per status (in the store) and the queue's length.
  RunCounts counts() const;
  //! RK4 substeps integrated by the runs of this process.
  std::uint64_t substeps() const { return figures_.substeps.load(); }
  //! Adds substeps integrated elsewhere (POST /api/simulate).
  void add_substeps(std::uint64_t n) { figures_.substeps += n; }
  //! The MPC solve times of the runs of this process so far.
  SolveTimes solve_times() const;
  //! Where the runs are kept ("memory" or the database file).
  std::string store_location() const;
  //! The one table of runs and studies.
  JobTable& jobs() { return table_; }
  const JobTable& jobs() const { return table_; }

  //! Cancels a queued or running job (Job::cancel) and gives its place in the queue back; a
  //! study's final events are stored at once. False if it had already reached a final status.
  bool cancel(const std::shared_ptr<Job>& job);

  //! Cancels every job and queued work, and stops taking new ones; returns at once.
  void begin_stop();
  //! begin_stop(), then waits for the workers and writes what the store does not have yet.
  void stop();

  //! Queues work that is not stored (an optimiser comparison) beside the jobs, first come,
  //! first served. Throws QueueFull, or ShuttingDown once stopping.
  void submit_work(std::shared_ptr<QueuedWork> work);
  //! Takes work out of the queue; false if a worker has it already (or it was not queued).
  bool withdraw(const std::shared_ptr<QueuedWork>& work);

  //! One of the --max-runs worker slots, taken by work done on another thread (POST
  //! /api/simulate, on its request thread): while the lease lives, one worker fewer takes jobs
  //! from the queue. A slot is free when no worker runs a job in it, no other lease holds it
  //! and no job waits in the queue for one (queued jobs come first). Waits up to `wait` for one
  //! (a cancelled run frees its slot at the core's next check); null if none came free, or
  //! once stopping.
  std::shared_ptr<void> take_slot(std::chrono::milliseconds wait);

  const ServerConfig& config() const { return config_; }
  //! begin_stop() has been called: work on a request thread (a simulation) should end now.
  bool stopping() const;

 private:
  //! Reserves `count` places in the queue, or throws QueueFull (its message speaking of runs or
  //! of runs and studies) / ShuttingDown (caller holds mutex_).
  void reserve_locked(std::size_t count, bool runs);
  //! Stores the jobs, then turns their reserved places into queue entries.
  void enqueue_stored(const std::vector<std::shared_ptr<Job>>& jobs,
                      const std::vector<std::shared_ptr<QueuedWork>>& work);
  void work();

  const ServerConfig config_;
  JobStore& store_;
  const RunViews views_;
  TaskPool pool_;
  RunFigures figures_;

  mutable std::mutex mutex_;
  std::condition_variable queued_;
  std::condition_variable slot_freed_;  ///< a worker or a lease let go of its slot
  std::deque<std::shared_ptr<QueuedWork>> queue_;
  //! Places taken by submissions being stored: they count against --max-queued with queue_.
  std::size_t reserved_ = 0;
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
  std::deque<std::shared_ptr<QueuedWork>>::iterator next_entry_locked();
  void start_paced_locked(std::shared_ptr<QueuedWork> work);
  std::vector<std::shared_ptr<QueuedWork>> running_work_; ///< work a worker has taken
  std::size_t leased_ = 0;  ///< worker slots held by take_slot()
  std::uint64_t next_group_ = 1;
  //! Written under mutex_ (the workers wait on it); atomic so that stopping(), asked once a
  //! sample by a simulation, reads it without the lock.
  std::atomic<bool> stopping_ = false;
  std::vector<std::thread> workers_;

  JobTable table_;  ///< last: its writer stops (writing what is left) before the rest goes
};

}  // namespace cdnc::server
