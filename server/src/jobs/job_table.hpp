#pragma once
// The one job table of runs and studies (private to cdnc_server), written once over both:
//
//  - Ids are handed out once (1, 2, …) and never reused; the next one is kept in the store.
//  - A job of this process is *active* until the store holds its final state. Then it is
//    *finished* (its id kept here) and stays a while in memory (*recent*), so that a client that
//    just watched it end reads it without a trip to the store. Any other job is read back from
//    the store when asked for.
//  - Retention: the finished jobs beyond --max-finished are deleted once stored, oldest first,
//    and for runs hidden at once (those whose final state is not stored yet count too);
//    drop_oldest() serves --max-data-mb.
//  - Writes: a job marked changed (touch) goes into the store writer's next batch. What a batch
//    holds of a job, and what a job read back from the store looks like, are its manager's
//    (Hooks): the bookkeeping around them is here.

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "integers.hpp"
#include "jobs/batched_writer.hpp"
#include "store/job_store.hpp"

namespace cdnc::server {

template <class Job>
class JobTable;

//! What the table keeps in a job: whether the store writer has its last changes.
class TableEntry {
 private:
  template <class Job>
  friend class JobTable;
  std::atomic<bool> dirty_{false};  ///< changed since the writer last looked
};

//! Records the ids of a job table's kind in a batch: the next id to hand out, the jobs to delete.
struct BatchIds {
  std::uint64_t WriteBatch::*next_id;
  std::vector<std::uint64_t> WriteBatch::*removed;
};
inline constexpr BatchIds kRunIds{&WriteBatch::next_id, &WriteBatch::removed};
inline constexpr BatchIds kStudyIds{&WriteBatch::next_study_id, &WriteBatch::removed_studies};

//! Job: a Run or a StudyJob (deriving from TableEntry, with an id() string).
template <class Job>
class JobTable {
 public:
  using Changes = std::map<std::uint64_t, std::shared_ptr<Job>>;

  //! What differs between runs and studies.
  struct Hooks {
    std::string noun;             ///< "run" or "study", for the log
    std::string plural;           ///< "runs" or "studies"
    BatchIds ids;                 ///< where a batch takes this kind's ids
    std::size_t recent = 16;      ///< finished jobs kept in memory after the store has them
    //! Adds the job's changes since its last write to the batch (as its last entry of this
    //! kind); returns whether the state written is final.
    std::function<bool(WriteBatch&, std::uint64_t id, Job&)> add_changes;
    //! The batch is stored: the job's entry, `index`-th of this kind, is in the store.
    std::function<void(const WriteBatch&, std::size_t index, Job&)> stored;
    //! The job as the store holds it, or null.
    std::function<std::shared_ptr<Job>(std::uint64_t id)> load;
    //! Whether the job has reached a final status (stored or not yet).
    std::function<bool(const Job&)> is_final;
    //! Whether the finished jobs beyond the cap are hidden as soon as a job ends (runs), or
    //! only once the writer drops them (studies, whose list reads the store).
    bool hide_at_once = true;
    //! Called after a batch stored some job's final state (further retention).
    std::function<void()> after_final;
    //! How long a batch gathers changes (BatchedWriter): event streams send only stored
    //! events, so this is also how late at most a computed event goes out.
    std::chrono::milliseconds gather{100};
  };

  JobTable(JobStore& store, int max_finished, Hooks hooks)
      : store_(store),
        max_finished_(static_cast<std::size_t>(std::max(max_finished, 0))),
        hooks_(std::move(hooks)),
        writer_([this](Changes changed) { write_changes(std::move(changed)); },
                [this](const std::exception& e) {
                  spdlog::error("cannot write {} to {}: {}", hooks_.plural, store_.location(),
                                e.what());
                },
                hooks_.gather) {}

  //! The writer's thread: after recover().
  void start() { writer_.start(); }
  //! Writes what is left and ends the writer's thread (idempotent).
  void stop() { writer_.stop(); }

  //! Takes the store's jobs over: ids from `next_id` on, `finished` those whose final state is
  //! stored (oldest first).
  void recovered(std::uint64_t next_id, const std::vector<std::uint64_t>& finished) {
    std::lock_guard lock(mutex_);
    next_id_ = std::max<std::uint64_t>({next_id_, next_id, 1});
    finished_.insert(finished.begin(), finished.end());
  }

  //! Hands out the next id and keeps `make(id)` active under it.
  std::shared_ptr<Job> add(const std::function<std::shared_ptr<Job>(std::uint64_t)>& make) {
    std::lock_guard lock(mutex_);
    const std::uint64_t number = next_id_++;
    auto job = make(number);
    active_.emplace(number, job);
    return job;
  }
  //! Forgets an active job that was never queued (its id stays taken).
  void forget(std::uint64_t number) {
    std::lock_guard lock(mutex_);
    active_.erase(number);
  }
  std::uint64_t next_id() const {
    std::lock_guard lock(mutex_);
    return next_id_;
  }

  //! The job with this id, or null (unknown, hidden by the cap, or dropped).
  std::shared_ptr<Job> find(const std::string& id) const {
    const std::uint64_t number = parse_id(id);
    if (number == 0) return nullptr;
    {
      std::lock_guard lock(mutex_);
      const auto over = over_cap_locked();
      if (std::find(over.begin(), over.end(), number) != over.end()) return nullptr;
      if (auto it = active_.find(number); it != active_.end()) return it->second;
      for (const auto& job : recent_) {
        if (job->id() == id) return job;
      }
    }
    auto job = hooks_.load(number);
    if (!job) return nullptr;
    std::lock_guard lock(mutex_);
    remember_locked(job);
    return job;
  }

  //! Calls f(active jobs by id, ids hidden by the cap) under the table's lock.
  template <class F>
  void read(F&& f) const {
    std::lock_guard lock(mutex_);
    f(static_cast<const Changes&>(active_), over_cap_locked());
  }
  //! The active jobs now.
  std::vector<std::shared_ptr<Job>> active() const {
    std::lock_guard lock(mutex_);
    std::vector<std::shared_ptr<Job>> jobs;
    for (const auto& [id, job] : active_) jobs.push_back(job);
    return jobs;
  }

  //! Marks a job changed for the writer (cheap when it is already marked).
  void touch(const std::shared_ptr<Job>& job) {
    if (job->dirty_.exchange(true)) return;
    writer_.mark(parse_id(job->id()), job);
  }
  //! Writes the changed jobs now and waits until the store has them; false if that failed.
  bool flush() { return writer_.flush_and_wait(); }

  //! Drops the finished jobs beyond --max-finished whose final state is stored, oldest first.
  void enforce_cap(const char* why) {
    std::vector<std::uint64_t> over;
    {
      std::lock_guard lock(mutex_);
      over = over_cap_locked();
      // Only jobs whose final state is stored: the others are dropped once it is.
      over.erase(std::remove_if(over.begin(), over.end(),
                                [&](std::uint64_t id) { return !finished_.count(id); }),
                 over.end());
    }
    drop(std::move(over), why);
  }
  //! Drops the oldest finished job (for --max-data-mb); false if there is none.
  bool drop_oldest(const char* why) {
    std::uint64_t oldest = 0;
    {
      std::lock_guard lock(mutex_);
      if (finished_.empty()) return false;
      oldest = *finished_.begin();
    }
    drop({oldest}, why);
    return true;
  }

 private:
  //! One batch: every changed job's record and new parts. Jobs whose final state it stored
  //! leave the active set.
  void write_changes(Changes changed) {
    if (changed.empty()) return;
    WriteBatch batch;
    std::vector<bool> finals;
    for (auto& [id, job] : changed) {
      job->dirty_ = false;  // before reading: a change from now on marks it again
      finals.push_back(hooks_.add_changes(batch, id, *job));
    }
    batch.*hooks_.ids.next_id = next_id();
    try {
      store_.write(batch);
    } catch (...) {
      // Nothing was written: every job is written whole on the next try.
      for (auto& [id, job] : changed) touch(job);
      throw;
    }
    bool any_final = false;
    std::size_t i = 0;
    for (auto& [id, job] : changed) {
      hooks_.stored(batch, i, *job);
      if (finals[i]) {
        any_final = true;
        std::lock_guard lock(mutex_);
        finished_.insert(id);
        if (active_.erase(id) > 0) remember_locked(job);
      }
      ++i;
    }
    if (any_final && hooks_.after_final) hooks_.after_final();
  }

  void drop(std::vector<std::uint64_t> ids, const char* why) {
    if (ids.empty()) return;
    WriteBatch batch;
    batch.*hooks_.ids.next_id = next_id();
    batch.*hooks_.ids.removed = ids;
    store_.write(batch);
    std::lock_guard lock(mutex_);
    for (std::uint64_t id : ids) {
      finished_.erase(id);
      active_.erase(id);
      spdlog::info("{} {} dropped ({})", hooks_.noun, id, why);
    }
    recent_.erase(std::remove_if(recent_.begin(), recent_.end(),
                                 [&](const std::shared_ptr<Job>& job) {
                                   return std::find(ids.begin(), ids.end(), parse_id(job->id())) !=
                                          ids.end();
                                 }),
                  recent_.end());
  }

  //! Finished jobs beyond --max-finished, oldest first. Those of this process that reached a
  //! final status the writer has not stored yet count: a client that saw a job finish sees the
  //! cap applied.
  std::vector<std::uint64_t> over_cap_locked() const {
    std::vector<std::uint64_t> finished(finished_.begin(), finished_.end());
    for (const auto& [id, job] : active_) {
      if (hooks_.hide_at_once && !finished_.count(id) && hooks_.is_final(*job)) finished.push_back(id);
    }
    if (finished.size() <= max_finished_) return {};
    std::sort(finished.begin(), finished.end());
    finished.resize(finished.size() - max_finished_);
    return finished;
  }

  void remember_locked(std::shared_ptr<Job> job) const {
    recent_.push_back(std::move(job));
    if (recent_.size() > hooks_.recent) recent_.pop_front();
  }

  JobStore& store_;
  const std::size_t max_finished_;
  const Hooks hooks_;

  mutable std::mutex mutex_;
  Changes active_;                                   ///< not yet stored in a final state, by id
  mutable std::deque<std::shared_ptr<Job>> recent_;  ///< finished, newest use last
  std::set<std::uint64_t> finished_;                 ///< ids of the finished jobs in the store
  std::uint64_t next_id_ = 1;

  BatchedWriter<Job> writer_;  ///< last: it stops (writing what is left) before the rest goes
};

}  // namespace cdnc::server
