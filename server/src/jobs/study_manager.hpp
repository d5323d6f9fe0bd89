#pragma once
// Robustness studies on the server (private to cdnc_server):
//
//  - A study is a Job (job.hpp) like a run: queued with the runs in the one queue and executed
//    by one of the workers (RunManager::submit_jobs), so studies and runs share the --max-runs
//    slots, the --max-queued cap and the tuning pool.
//  - Its trial lines, the decimated paths of the first trials, its event log and, once done, its
//    summary are kept in the store beside the runs, through the one job table (job_table.hpp):
//    a restart serves the same bytes, and a study the previous process did not finish is
//    `interrupted`.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "jobs/events.hpp"
#include "jobs/job_table.hpp"
#include "jobs/run_manager.hpp"
#include "cdnc/server/server_config.hpp"
#include "cdnc/study/study.hpp"
#include "store/job_store.hpp"

namespace cdnc::server {

//! Paths kept (decimated to kStudyPathPoints points) for trials 0 … kStudyPathTrials − 1.
inline constexpr int kStudyPathTrials = 100;
inline constexpr int kStudyPathPoints = 150;

struct StudySnapshot {
  std::string id;
  JobStatus status = JobStatus::queued;
  int completed = 0;  ///< trials reported
  int failed = 0;     ///< of those, failed
  std::chrono::system_clock::time_point created, started, finished;
  std::string error;
  //! study-summary's document, once done.
  std::shared_ptr<const nlohmann::ordered_json> summary;
};

//! A study's status event: {"status", "progress", "completed", "failed"}.
std::string study_status_data(JobStatus status, double progress, int completed, int failed);
//! A study's done event: {"status", "completed", "failed", "error" (if any)}.
std::string study_done_data(JobStatus status, int completed, int failed, const std::string& error);

class StudyJob;

//! How the API renders a study (api/views.cpp) from a consistent snapshot; the store
//! keeps these documents.
struct StudyViews {
  std::function<std::string(const StudyJob&, const StudySnapshot&)> entry;
  std::function<std::string(const StudyJob&, const StudySnapshot&)> detail;
};

class StudyJob final : public Job {
 public:
  //! `notes`: warnings of the request (a study of an on-line run with tune false), listed
  //! before the base's reference feasibility warnings. `views` render its stored documents.
  StudyJob(std::uint64_t number, Study study, std::optional<std::string> source_run,
           std::shared_ptr<const StudyViews> views, std::vector<Warning> notes = {});
  //! A study read back from the store: its documents and parts as they were served.
  StudyJob(const StudyRecord& record, std::vector<std::string> events, std::string trial_lines,
           const std::string& paths);

  const Study& study() const { return study_; }
  //! The request's warnings, then the base's reference feasibility warnings (PATHS.md), worked
  //! out once at submission.
  const std::vector<Warning>& base_warnings() const { return base_warnings_; }
  //! The run whose configuration and weights the study took (`"run": ID`), if any.
  const std::optional<std::string>& source_run() const { return source_run_; }
  //! The stored record of a study read from the store (its documents are served as stored);
  //! null for a study of this process.
  const StudyRecord* stored() const { return stored_.get(); }

  StudySnapshot snapshot() const;
  //! The trial lines so far, each ending in "\n", in trial order.
  std::string trial_lines() const;
  //! {"paths": [{"path": [[x, y]…], "trial"}…]} of the first kStudyPathTrials trials so far.
  std::string paths_document() const;

  // QueuedWork: a worker runs the study with the pool the runs share.
  void execute(TaskPool& pool) override;

  // Job: the store writer's side.
  bool add_changes(WriteBatch& batch) override;
  void stored(const WriteBatch& batch) override;

 private:
  JobStatus status_locked() const override { return state_.status; }
  void finish_locked(JobStatus status) override;
  //! Records one trial (its line, path and events); false once the study is final.
  void record_trial(const TrialResult& trial);

  const Study study_;
  const std::vector<Warning> base_warnings_;
  const std::optional<std::string> source_run_;
  const std::shared_ptr<const StudyViews> views_;  ///< null for a study read from the store

  StudySnapshot state_;
  std::vector<std::string> lines_;         ///< trial lines, each ending in "\n"
  std::vector<TrialRecord> records_;
  std::vector<std::string> path_entries_;  ///< {"path", "trial"} documents
  int reported_percent_ = -1;
  std::shared_ptr<const StudyRecord> stored_;

  // The store writer's side (its thread only).
  std::uint64_t stored_events_ = 0, stored_lines_ = 0, stored_paths_ = 0;
  std::size_t batch_index_ = 0;  ///< its entry in the batch being written
};

//! One entry of GET /api/studies: a study of this process, or a stored entry.
struct StudyListing {
  std::shared_ptr<StudyJob> live;
  std::string entry;  ///< when `live` is null
};

//! Submission, lookup and listing of studies; their queue, table and retention are the runs'
//! (RunManager, JobTable).
class StudyManager {
 public:
  StudyManager(RunManager& runs, JobStore& store, StudyViews views);
  StudyManager(const StudyManager&) = delete;
  StudyManager& operator=(const StudyManager&) = delete;

  //! Stores a validated study and queues it with the runs. Throws QueueFull beyond
  //! --max-queued queued runs and studies, StoreError if it cannot be stored.
  std::shared_ptr<StudyJob> submit(const Study& study, std::optional<std::string> source_run,
                                   std::vector<Warning> notes = {});
  //! The study with this id (of this process or from the store), or null.
  std::shared_ptr<StudyJob> find(const std::string& id) const;
  //! Newest first.
  std::vector<StudyListing> list() const;
  //! Cancels a queued or running study (the core stops between trials); false if already final.
  bool cancel(const std::shared_ptr<StudyJob>& job) { return runs_.cancel(job); }

 private:
  RunManager& runs_;
  JobStore& store_;
  const std::shared_ptr<const StudyViews> views_;
};

}  // namespace cdnc::server
