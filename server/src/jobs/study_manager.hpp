#pragma once
// Robustness studies on the server (private to cdnc_server):
//
//  - A study is queued with the runs and executed by one of the run workers
//    (RunManager::submit_work), so studies and runs share the --max-runs slots, the --max-queued
//    cap and the tuning pool.
//  - Its trial lines, the decimated paths of the first trials, its event log and, once done, its
//    summary are kept in the store beside the runs, through a job table of its own
//    (job_table.hpp): a restart serves the same bytes, and a study the previous process did not
//    finish is `interrupted`.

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
  RunStatus status = RunStatus::queued;
  int completed = 0;  ///< trials reported
  int failed = 0;     ///< of those, failed
  std::chrono::system_clock::time_point created, started, finished;
  std::string error;
  //! study-summary's document, once done.
  std::shared_ptr<const nlohmann::ordered_json> summary;
};

class StudyManager;

class StudyJob final : public QueuedWork,
                       public TableEntry,
                       public std::enable_shared_from_this<StudyJob> {
 public:
  //! `notes`: warnings of the request (a study of an on-line run with tune false), listed
  //! before the base's reference feasibility warnings.
  StudyJob(std::string id, Study study, std::optional<std::string> source_run,
           std::weak_ptr<StudyManager> manager, std::vector<Warning> notes = {});
  //! A study read back from the store: its documents and parts as they were served.
  StudyJob(const StudyRecord& record, std::vector<std::string> events, std::string trial_lines,
           const std::string& paths);

  const std::string& id() const { return id_; }
  const Study& study() const { return study_; }
  //! The request's warnings, then the base's reference feasibility warnings (PATHS.md), worked
  //! out once at submission.
  const std::vector<Warning>& base_warnings() const { return base_warnings_; }
  //! The run whose configuration and weights the study took (`"run": ID`), if any.
  const std::optional<std::string>& source_run() const { return source_run_; }
  const EventLog& events() const { return events_; }
  //! The stored record of a study read from the store (its documents are served as stored);
  //! null for a study of this process.
  const StudyRecord* stored() const { return stored_.get(); }

  StudySnapshot snapshot() const;
  //! The trial lines so far, each ending in "\n", in trial order.
  std::string trial_lines() const;
  //! {"paths": [{"path": [[x, y]…], "trial"}…]} of the first kStudyPathTrials trials so far.
  std::string paths_document() const;

  // QueuedWork: a run worker runs the study; begin_stop() cancels it.
  void execute(TaskPool& pool) override;
  void cancel() override;

 private:
  friend class StudyManager;
  void finish_locked(RunStatus status);

  const std::string id_;
  const Study study_;
  const std::vector<Warning> base_warnings_;
  const std::optional<std::string> source_run_;
  const std::weak_ptr<StudyManager> manager_;
  std::atomic<bool> cancel_{false};

  mutable std::mutex mutex_;
  StudySnapshot state_;
  std::vector<std::string> lines_;         ///< trial lines, each ending in "\n"
  std::vector<TrialRecord> records_;
  std::vector<std::string> path_entries_;  ///< {"path", "trial"} documents
  int reported_percent_ = -1;
  EventLog events_;
  std::shared_ptr<const StudyRecord> stored_;

  // The store writer's side (its thread only).
  std::uint64_t stored_events_ = 0, stored_lines_ = 0, stored_paths_ = 0;
};

//! How the API renders a study (api/views.cpp) from a consistent snapshot; the store
//! keeps these documents.
struct StudyViews {
  std::function<std::string(const StudyJob&, const StudySnapshot&)> entry;
  std::function<std::string(const StudyJob&, const StudySnapshot&)> detail;
};

//! One entry of GET /api/studies: a study of this process, or a stored entry.
struct StudyListing {
  std::shared_ptr<StudyJob> live;
  std::string entry;  ///< when `live` is null
};

class StudyManager : public std::enable_shared_from_this<StudyManager> {
 public:
  //! Takes the studies of the runs' store over: queued or running ones become interrupted.
  //! Throws StoreError if the store fails meanwhile.
  StudyManager(const ServerConfig& config, RunManager& runs, JobStore& store, StudyViews views);
  ~StudyManager();
  StudyManager(const StudyManager&) = delete;
  StudyManager& operator=(const StudyManager&) = delete;

  //! Queues a validated study with the runs and stores it. Throws QueueFull beyond
  //! --max-queued queued runs and studies, StoreError if it cannot be stored.
  std::shared_ptr<StudyJob> submit(const Study& study, std::optional<std::string> source_run,
                                   std::vector<Warning> notes = {});
  //! The study with this id (of this process or from the store), or null.
  std::shared_ptr<StudyJob> find(const std::string& id) const;
  //! Newest first.
  std::vector<StudyListing> list() const;
  //! Cancels a queued or running study (the core stops between trials); false if already final.
  bool cancel(const std::shared_ptr<StudyJob>& job);

 private:
  friend class StudyJob;
  void execute(const std::shared_ptr<StudyJob>& job, TaskPool& pool);
  void recover();
  //! The table's hooks: how a study is written to the store and read back.
  JobTable<StudyJob>::Hooks table_hooks();

  const ServerConfig config_;
  RunManager& runs_;
  JobStore& store_;
  const StudyViews views_;

  JobTable<StudyJob> table_;  ///< last: its writer stops (writing what is left) before the rest goes
};

}  // namespace cdnc::server
