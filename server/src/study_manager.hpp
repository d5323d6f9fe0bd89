#pragma once
// Robustness studies on the server: a queue of studies, one run at a time by a study worker on
// the tuning pool the runs share (leased like a run's, so a study and the runs divide the
// cores), with the trial lines,
// the decimated paths of the first trials, an event log and, once done, the summary.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cdnc/server/events.hpp"
#include "cdnc/server/run_manager.hpp"
#include "cdnc/server/server_config.hpp"
#include "cdnc/study.hpp"
#include "cdnc/task_pool.hpp"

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
};

class StudyJob {
 public:
  StudyJob(std::string id, Study study, std::optional<std::string> source_run);

  const std::string& id() const { return id_; }
  const Study& study() const { return study_; }
  //! The run whose configuration and weights the study took (`"run": ID`), if any.
  const std::optional<std::string>& source_run() const { return source_run_; }
  const EventLog& events() const { return events_; }

  StudySnapshot snapshot() const;
  //! The trial lines so far, each ending in "\n", in trial order.
  std::string trial_lines() const;
  //! {"paths": [{"trial", "path": [[x, y]…]}…]} of the first kStudyPathTrials trials so far.
  nlohmann::json paths() const;
  //! The summary (study-summary's document), once done.
  std::optional<nlohmann::ordered_json> summary() const;

 private:
  friend class StudyManager;
  void finish_locked(RunStatus status);

  const std::string id_;
  const Study study_;
  const std::optional<std::string> source_run_;
  std::atomic<bool> cancel_{false};

  mutable std::mutex mutex_;
  StudySnapshot state_;
  std::vector<std::string> lines_;
  std::vector<TrialRecord> records_;
  std::vector<std::pair<int, std::vector<PathPoint>>> paths_;
  std::optional<nlohmann::ordered_json> summary_;
  int reported_percent_ = -1;
  EventLog events_;
};

class StudyManager {
 public:
  StudyManager(const ServerConfig& config, TaskPool& pool);
  ~StudyManager();
  StudyManager(const StudyManager&) = delete;
  StudyManager& operator=(const StudyManager&) = delete;

  //! Queues a validated study. Throws QueueFull beyond max_queued_runs queued studies.
  std::shared_ptr<StudyJob> submit(const Study& study, std::optional<std::string> source_run);
  std::shared_ptr<StudyJob> find(const std::string& id) const;
  //! Newest first.
  std::vector<std::shared_ptr<StudyJob>> list() const;
  //! Cancels a queued or running study (the core stops between trials); false if already final.
  bool cancel(const std::shared_ptr<StudyJob>& job);
  //! Cancels everything, stops the worker.
  void stop();

 private:
  void work();
  void execute(const std::shared_ptr<StudyJob>& job);

  const ServerConfig config_;
  TaskPool& pool_;
  mutable std::mutex mutex_;
  std::condition_variable queued_;
  std::deque<std::shared_ptr<StudyJob>> queue_;
  std::map<std::uint64_t, std::shared_ptr<StudyJob>> studies_;
  std::uint64_t next_id_ = 1;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace cdnc::server
