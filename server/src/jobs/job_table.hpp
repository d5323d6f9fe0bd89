#pragma once
// The one job table of runs and studies (private to cdnc_server):
//
//  - Ids are handed out once per kind (run 1, 2, …; study 1, 2, …) and never reused; the next
//    ones are kept in the store.
//  - A job of this process is *active* until the store holds its final state. Then it is
//    *finished* (its id kept here) and stays a while in memory (*recent*), so that a client that
//    just watched it end reads it without a trip to the store. Any other job is read back from
//    the store when asked for.
//  - One retention policy over both kinds (enforce_retention, on the writer's thread after a
//    batch stored a final state): per kind, the finished jobs beyond --max-finished are hidden
//    as soon as they end (a client that saw a job finish sees the cap applied) and deleted once
//    stored, oldest first; beyond --max-data-mb the oldest finished study goes first, then the
//    oldest finished run. No lock is held across the store's I/O.
//  - One recovery (recover): the jobs the store holds unfinished become interrupted.
//  - Writes: a job marked changed (touch) goes into the store writer's next batch, runs and
//    studies in one transaction. What a batch holds of a job is the job's own (Job::add_changes).

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "jobs/batched_writer.hpp"
#include "jobs/job.hpp"

namespace cdnc::server {

class JobStore;

struct RetentionLimits {
  int max_finished = 1000;       ///< finished jobs kept per kind (--max-finished)
  std::size_t max_data_bytes = 0;  ///< stored bytes kept, 0: no cap (--max-data-mb)
};

class JobTable {
 public:
  //! `gather`: how long a batch gathers changes (BatchedWriter). Event streams send only stored
  //! events, so this is also how late at most a computed event goes out.
  JobTable(JobStore& store, RetentionLimits limits, std::chrono::milliseconds gather);
  ~JobTable();
  JobTable(const JobTable&) = delete;
  JobTable& operator=(const JobTable&) = delete;

  //! Takes the store's jobs over: queued or running ones (the previous process did not finish
  //! them) become interrupted, ids go on after the largest stored, and retention applies.
  //! Before start(). Throws StoreError.
  void recover();
  //! The writer's thread: after recover().
  void start();
  //! Writes what is left and ends the writer's thread (idempotent).
  void stop();

  //! Hands out the next id of `kind` and keeps `make(number)` (a shared_ptr to a Job of that
  //! kind) active under it.
  template <class Make>
  auto add(JobKind kind, Make&& make) {
    std::lock_guard lock(mutex_);
    Kind& k = kinds_[static_cast<std::size_t>(kind)];
    const std::uint64_t number = k.next_id++;
    auto job = make(number);
    job->table_ = this;
    k.active.emplace(number, job);
    return job;
  }
  std::uint64_t next_id(JobKind kind) const;

  //! The job with this id, or null (unknown, hidden by the cap, or dropped).
  std::shared_ptr<Job> find(JobKind kind, const std::string& id) const;

  using Active = std::map<std::uint64_t, std::shared_ptr<Job>>;
  //! Calls f(active jobs of `kind` by id, hidden(id) → whether the cap hides it) under the
  //! table's lock.
  template <class F>
  void read(JobKind kind, F&& f) const {
    std::lock_guard lock(mutex_);
    const Kind& k = kinds_[static_cast<std::size_t>(kind)];
    f(static_cast<const Active&>(k.active), [&k](std::uint64_t id) { return hidden_locked(k, id); });
  }
  //! The active jobs now (both kinds).
  std::vector<std::shared_ptr<Job>> active() const;

  //! Marks a job changed for the writer (cheap when it is already marked).
  void touch(const std::shared_ptr<Job>& job);
  //! Writes the changed jobs now and waits until the store has them; false if that failed.
  bool flush() { return writer_.flush_and_wait(); }

  //! Applies --max-finished and --max-data-mb now; the writer's thread calls it after a batch
  //! that stored a final state.
  void enforce_retention();

  const std::string& location() const { return location_; }

 private:
  using Changes = BatchedWriter<Job>::Changes;
  struct Kind {
    Active active;                             ///< not yet stored in a final state, by id
    std::deque<std::shared_ptr<Job>> recent;   ///< finished, newest use last
    std::set<std::uint64_t> finished;          ///< finished ids whose final state is stored
    //! finished, and those of this process that reached a final status the writer has not
    //! stored yet: what --max-finished counts.
    std::set<std::uint64_t> ended;
    //! The ids in `ended` below this one are over the cap (0: none). Kept as `ended` changes,
    //! so a lookup neither copies nor sorts.
    std::uint64_t keep_from = 0;
    std::uint64_t next_id = 1;
    std::size_t recent_cap = 16;
  };
  static bool hidden_locked(const Kind& k, std::uint64_t id) { return id < k.keep_from && k.ended.count(id); }
  void ended_changed_locked(Kind& k);
  static std::uint64_t key(JobKind kind, std::uint64_t number) {
    return number << 1 | static_cast<std::uint64_t>(kind);
  }

  void write_changes(Changes changed);
  //! Deletes these finished jobs of `kind` from the store, then from the table (no lock held
  //! across the store's write).
  void drop(JobKind kind, std::vector<std::uint64_t> ids, const char* why);
  std::shared_ptr<Job> load(JobKind kind, std::uint64_t number) const;
  void remember_locked(Kind& k, std::shared_ptr<Job> job) const;

  JobStore& store_;
  const RetentionLimits limits_;
  const std::string location_;

  mutable std::mutex mutex_;
  mutable Kind kinds_[kJobKinds];

  BatchedWriter<Job> writer_;  ///< last: it stops (writing what is left) before the rest goes
};

}  // namespace cdnc::server
