#pragma once
// What runs and studies share (private to cdnc_server): one status, one event log, one cancel,
// one finish and one way to the store.
//
//  - QueuedWork is what the workers' one queue holds: a job (run, study) or other work (an
//    optimiser comparison, kept in memory only). The queue is RunManager's.
//  - Job is a run or a study: work with an id, a status (JobStatus), an event log its streams
//    read, a cancel flag the core checks, and the store writer's side (add_changes, stored).
//    A job is kept by the one JobTable (job_table.hpp), which it tells of each change
//    (changed()); its locked state is its own, changed only by its own members.

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cdnc/tuning/task_pool.hpp"
#include "jobs/events.hpp"

namespace cdnc::server {

class JobTable;
struct WriteBatch;

//! The status of a run or a study. `interrupted`: the server stopped without a chance to finish
//! the job (killed, crashed, power cut); a job found queued or running in the store at start
//! becomes interrupted.
enum class JobStatus { queued, running, done, failed, cancelled, interrupted };

const char* to_string(JobStatus status);
//! The status of this name, or nullopt.
std::optional<JobStatus> job_status_from(const std::string& name);
//! done, failed, cancelled and interrupted are final.
bool is_final(JobStatus status);

//! Recovery, for runs and studies alike: the stored documents of a job the previous process did
//! not finish, rewritten as interrupted (`status` in both, `finished` now and `error` in the
//! detail; the rest says what was last known). Returns the detail as it was stored.
nlohmann::json interrupt_documents(std::string& entry, std::string& detail, const char* error);

//! Work that waits in the workers' one queue, counts against --max-queued and takes one of the
//! --max-runs worker slots while it runs (RunManager).
class QueuedWork {
 public:
  virtual ~QueuedWork() = default;
  //! Does the work on a worker, with the tuning pool every job shares; returns once it is done
  //! or cancelled.
  virtual void execute(TaskPool& pool) = 0;
  //! Cancels it, queued or running; false if it had already ended. Any thread.
  virtual bool cancel() = 0;
  //! Paced work (a run with realtime_factor > 0) sleeps most of the time: it gets a thread of
  //! its own rather than a worker.
  virtual bool paced() const { return false; }
};

//! The two kinds of stored job: each has ids of its own (1, 2, …) and its own store tables.
enum class JobKind { run = 0, study = 1 };
inline constexpr std::size_t kJobKinds = 2;
const char* noun(JobKind kind);    ///< "run", "study"
const char* plural(JobKind kind);  ///< "runs", "studies"

class Job : public QueuedWork, public std::enable_shared_from_this<Job> {
 public:
  //! A job of this process.
  Job(JobKind kind, std::uint64_t number)
      : kind_(kind), number_(number), id_(std::to_string(number)) {}
  //! A finished job read back from the store, with its stored events (a closed log).
  Job(JobKind kind, std::uint64_t number, std::vector<std::string> stored_events)
      : events_(std::move(stored_events)), kind_(kind), number_(number), id_(std::to_string(number)) {}
  ~Job() override = default;
  Job(const Job&) = delete;
  Job& operator=(const Job&) = delete;

  //! Run or study (a Run's kind() is its controller kind).
  JobKind job_kind() const { return kind_; }
  std::uint64_t number() const { return number_; }
  const std::string& id() const { return id_; }
  const EventLog& events() const { return events_; }
  JobStatus status() const {
    std::lock_guard lock(mutex_);
    return status_locked();
  }
  bool final() const { return is_final(status()); }

  //! A queued or running job becomes `cancelled` at once: its stream gets the final events, and
  //! a running worker stops at the core's next check. False if it had already ended.
  bool cancel() override;

  // The store writer's side (the table's writer thread only).
  //! Adds the job's changes since its last write to the batch; returns whether the state
  //! written is final.
  virtual bool add_changes(WriteBatch& batch) = 0;
  //! The batch add_changes wrote into is stored.
  virtual void stored(const WriteBatch& batch) = 0;

 protected:
  //! Tells the table the job changed (its writer stores the change in its next batch). Not
  //! under mutex_.
  void changed();
  //! The status (caller holds mutex_).
  virtual JobStatus status_locked() const = 0;
  //! Sets a final status, publishes it and closes the log (caller holds mutex_).
  virtual void finish_locked(JobStatus status) = 0;

  mutable std::mutex mutex_;
  std::condition_variable cancelled_;  ///< wakes a worker that paces or waits
  std::atomic<bool> cancel_{false};    ///< the core's cancel flag
  EventLog events_;

 private:
  friend class JobTable;
  const JobKind kind_;
  const std::uint64_t number_;
  const std::string id_;
  JobTable* table_ = nullptr;        ///< set once by JobTable::add
  std::atomic<bool> dirty_{false};   ///< changed since the writer last looked
};

}  // namespace cdnc::server
