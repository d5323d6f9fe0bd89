#include "study_manager.hpp"

#include <spdlog/spdlog.h>

#include "cdnc/io/json.hpp"
#include "cdnc/io/study_json.hpp"

namespace cdnc::server {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

std::string status_data(const StudySnapshot& s, int trials) {
  return json{{"status", to_string(s.status)},
              {"progress", trials > 0 ? static_cast<double>(s.completed) / trials : 0.0},
              {"completed", s.completed},
              {"failed", s.failed}}
      .dump();
}

}  // namespace

StudyJob::StudyJob(std::string id, Study study, std::optional<std::string> source_run)
    : id_(std::move(id)), study_(std::move(study)), source_run_(std::move(source_run)) {
  state_.id = id_;
  state_.created = std::chrono::system_clock::now();
}

StudySnapshot StudyJob::snapshot() const {
  std::lock_guard lock(mutex_);
  return state_;
}

std::string StudyJob::trial_lines() const {
  std::lock_guard lock(mutex_);
  std::string text;
  for (const std::string& line : lines_) text += line + "\n";
  return text;
}

json StudyJob::paths() const {
  std::lock_guard lock(mutex_);
  json list = json::array();
  for (const auto& [trial, path] : paths_) list.push_back({{"trial", trial}, {"path", io::path_to_json(path)}});
  return {{"paths", std::move(list)}};
}

std::optional<ordered_json> StudyJob::summary() const {
  std::lock_guard lock(mutex_);
  return summary_;
}

void StudyJob::finish_locked(RunStatus status) {
  state_.status = status;
  state_.finished = std::chrono::system_clock::now();
  if (status == RunStatus::done) {
    std::vector<std::string> fields;
    for (const Variation& v : study_.variations) fields.emplace_back(to_string(v.field));
    summary_ = io::summary_to_json(summarize(fields, records_));
  }
  json done{{"status", to_string(status)}, {"completed", state_.completed}, {"failed", state_.failed}};
  if (!state_.error.empty()) done["error"] = state_.error;
  events_.close(status_data(state_, study_.trials), done.dump());
}

StudyManager::StudyManager(const ServerConfig& config, TaskPool& pool) : config_(resolved(config)), pool_(pool) {
  worker_ = std::thread([this] { work(); });
}

StudyManager::~StudyManager() { stop(); }

std::shared_ptr<StudyJob> StudyManager::submit(const Study& study, std::optional<std::string> source_run) {
  std::lock_guard lock(mutex_);
  if (stopping_) throw std::runtime_error("the server is stopping");
  if (static_cast<int>(queue_.size()) >= config_.max_queued_runs) {
    throw QueueFull("too many queued studies (at most " + std::to_string(config_.max_queued_runs) +
                    "); try again when one has finished");
  }
  const std::uint64_t number = next_id_++;
  auto job = std::make_shared<StudyJob>(std::to_string(number), study, std::move(source_run));
  {
    std::lock_guard job_lock(job->mutex_);
    job->events_.append(EventType::status, status_data(job->state_, study.trials));
  }
  studies_.emplace(number, job);
  queue_.push_back(job);
  // Keep at most max_finished_runs finished studies, dropping the oldest.
  int finished = 0;
  for (auto it = studies_.rbegin(); it != studies_.rend(); ++it) {
    if (is_final(it->second->snapshot().status)) ++finished;
  }
  for (auto it = studies_.begin(); it != studies_.end() && finished > config_.max_finished_runs;) {
    if (is_final(it->second->snapshot().status)) {
      it = studies_.erase(it);
      --finished;
    } else {
      ++it;
    }
  }
  queued_.notify_one();
  return job;
}

std::shared_ptr<StudyJob> StudyManager::find(const std::string& id) const {
  std::lock_guard lock(mutex_);
  for (const auto& [number, job] : studies_) {
    if (job->id() == id) return job;
  }
  return nullptr;
}

std::vector<std::shared_ptr<StudyJob>> StudyManager::list() const {
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<StudyJob>> all;
  for (auto it = studies_.rbegin(); it != studies_.rend(); ++it) all.push_back(it->second);
  return all;
}

bool StudyManager::cancel(const std::shared_ptr<StudyJob>& job) {
  {
    std::lock_guard lock(mutex_);
    for (auto it = queue_.begin(); it != queue_.end(); ++it) {
      if (*it == job) {
        queue_.erase(it);
        break;
      }
    }
  }
  job->cancel_.store(true);
  std::lock_guard job_lock(job->mutex_);
  if (is_final(job->state_.status)) return false;
  job->finish_locked(RunStatus::cancelled);
  return true;
}

void StudyManager::stop() {
  std::vector<std::shared_ptr<StudyJob>> all;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    for (const auto& [number, job] : studies_) all.push_back(job);
  }
  queued_.notify_all();
  for (const auto& job : all) cancel(job);
  if (worker_.joinable()) worker_.join();
}

void StudyManager::work() {
  for (;;) {
    std::shared_ptr<StudyJob> job;
    {
      std::unique_lock lock(mutex_);
      queued_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      job = queue_.front();
      queue_.pop_front();
    }
    execute(job);
  }
}

void StudyManager::execute(const std::shared_ptr<StudyJob>& job) {
  {
    std::lock_guard lock(job->mutex_);
    if (is_final(job->state_.status)) return;
    job->state_.status = RunStatus::running;
    job->state_.started = std::chrono::system_clock::now();
    job->events_.append(EventType::status, status_data(job->state_, job->study_.trials));
  }
  spdlog::info("study {} running: {} trials", job->id(), job->study_.trials);
  StudyOptions options;
  options.pool = &pool_;  // the runs' pool: a study and the runs share the cores
  options.cancel = &job->cancel_;
  options.path_trials = kStudyPathTrials;
  options.path_points = kStudyPathPoints;
  try {
    const bool complete = run_study(job->study_, options, [&](const TrialResult& trial) {
      ordered_json line = io::trial_to_json(job->study_, trial);
      std::string text = line.dump();
      std::string event_text = text;
      if (!trial.path.empty()) {
        line["path"] = io::path_to_json(trial.path);
        event_text = line.dump();
      }
      std::vector<std::string> fields;
      std::lock_guard lock(job->mutex_);
      if (is_final(job->state_.status)) return;
      TrialRecord record;
      record.trial = trial.trial;
      record.values = trial.values;
      record.failed = trial.failed;
      for (std::size_t m = 0; m < kMetricNames.size(); ++m) {
        record.metrics[m] = metric_value(trial.metrics, static_cast<int>(m));
      }
      job->records_.push_back(std::move(record));
      job->lines_.push_back(std::move(text));
      if (!trial.path.empty()) job->paths_.emplace_back(trial.trial, trial.path);
      ++job->state_.completed;
      if (trial.failed) ++job->state_.failed;
      job->events_.append(EventType::trial, event_text);
      const int percent = job->state_.completed * 100 / job->study_.trials;
      if (percent > job->reported_percent_) {
        job->reported_percent_ = percent;
        job->events_.append(EventType::status, status_data(job->state_, job->study_.trials));
      }
    });
    std::lock_guard lock(job->mutex_);
    if (!is_final(job->state_.status)) job->finish_locked(complete ? RunStatus::done : RunStatus::cancelled);
  } catch (const std::exception& e) {
    std::lock_guard lock(job->mutex_);
    job->state_.error = e.what();
    if (!is_final(job->state_.status)) job->finish_locked(RunStatus::failed);
  }
  const StudySnapshot s = job->snapshot();
  spdlog::info("study {} {}: {} of {} trials, {} failed", job->id(), to_string(s.status), s.completed,
               job->study_.trials, s.failed);
}

}  // namespace cdnc::server
