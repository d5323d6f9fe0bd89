// The study manager (study_manager.hpp): a study's submission, its execution on a run worker and
// the trial lines, paths and events it records.
#include "jobs/study_manager.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>

#include "cdnc/io/json.hpp"
#include "cdnc/io/study_json.hpp"
#include "timestamp.hpp"

namespace cdnc::server {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

//! Finished studies kept in memory after the store has them (a study's lines can be megabytes).
constexpr std::size_t kRecentStudies = 4;
//! As for runs: a study's changes are gathered this long and written in one transaction.

constexpr const char* kInterruptedError =
    "the server stopped before the study finished (it was killed or crashed)";

std::string status_data(RunStatus status, double progress, int completed, int failed) {
  return json{{"status", to_string(status)},
              {"progress", progress},
              {"completed", completed},
              {"failed", failed}}
      .dump();
}

std::string status_data(const StudySnapshot& s, int trials) {
  return status_data(s.status, trials > 0 ? static_cast<double>(s.completed) / trials : 0.0,
                     s.completed, s.failed);
}

std::string done_data(RunStatus status, int completed, int failed, const std::string& error) {
  json done{{"status", to_string(status)}, {"completed", completed}, {"failed", failed}};
  if (!error.empty()) done["error"] = error;
  return done.dump();
}

std::uint64_t parse_id(const std::string& id) {
  std::uint64_t number = 0;
  const auto* end = id.data() + id.size();
  auto [ptr, ec] = std::from_chars(id.data(), end, number);
  if (id.empty() || ec != std::errc() || ptr != end || id[0] == '0') return 0;
  return number;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// StudyJob

StudyJob::StudyJob(std::string id, Study study, std::optional<std::string> source_run,
                   std::weak_ptr<StudyManager> manager)
    : id_(std::move(id)),
      study_(std::move(study)),
      base_warnings_(make_run_grid(study_.base).warnings),
      source_run_(std::move(source_run)),
      manager_(std::move(manager)) {
  state_.id = id_;
  state_.created = std::chrono::system_clock::now();
}

StudyJob::StudyJob(const StudyRecord& record, std::vector<std::string> events, std::string trial_lines,
                   const std::string& paths)
    : id_(std::to_string(record.id)), events_(std::move(events)),
      stored_(std::make_shared<const StudyRecord>(record)) {
  state_.id = id_;
  state_.status = run_status_from(record.status).value_or(RunStatus::interrupted);
  lines_.push_back(std::move(trial_lines));
  for (std::string& entry : split_lines(paths)) {
    if (!entry.empty() && entry.back() == '\n') entry.pop_back();
    path_entries_.push_back(std::move(entry));
  }
}

StudySnapshot StudyJob::snapshot() const {
  std::lock_guard lock(mutex_);
  return state_;
}

std::string StudyJob::trial_lines() const {
  std::lock_guard lock(mutex_);
  std::size_t size = 0;
  for (const std::string& line : lines_) size += line.size();
  std::string text;
  text.reserve(size);
  for (const std::string& line : lines_) text += line;
  return text;
}

std::string StudyJob::paths_document() const {
  // The same bytes as dumping {"paths": [entry…]} whole: entries are kept dumped.
  std::lock_guard lock(mutex_);
  std::string text = "{\"paths\":[";
  for (std::size_t i = 0; i < path_entries_.size(); ++i) {
    if (i > 0) text += ',';
    text += path_entries_[i];
  }
  return text + "]}";
}

void StudyJob::execute() {
  if (auto manager = manager_.lock()) manager->execute(shared_from_this());
}

void StudyJob::cancel() {
  if (auto manager = manager_.lock()) manager->cancel(shared_from_this());
}

void StudyJob::finish_locked(RunStatus status) {
  state_.status = status;
  state_.finished = std::chrono::system_clock::now();
  if (status == RunStatus::done) {
    std::vector<std::string> fields;
    for (const Variation& v : study_.variations) fields.emplace_back(to_string(v.field));
    state_.summary = std::make_shared<const ordered_json>(io::summary_to_json(summarize(fields, records_)));
  }
  // Only the summary needed them; a finished study keeps its lines for the API.
  records_.clear();
  records_.shrink_to_fit();
  events_.close(status_data(state_, study_.trials),
                done_data(status, state_.completed, state_.failed, state_.error));
}

// ---------------------------------------------------------------------------------------------
// StudyManager

StudyManager::StudyManager(const ServerConfig& config, RunManager& runs, StudyViews views)
    : config_(resolved(config)),
      runs_(runs),
      store_(runs.store()),
      views_(std::move(views)),
      writer_([this](BatchedWriter<StudyJob>::Changes changed) { write_changes(std::move(changed)); },
              [this](const std::exception& e) {
                spdlog::error("cannot write studies to {}: {}", store_.location(), e.what());
              }) {
  recover();
  writer_.start();
  // Under --max-data-mb the oldest finished study goes before any run.
  runs_.set_data_trimmer([this] { return drop_oldest(); });
}

StudyManager::~StudyManager() {
  runs_.set_data_trimmer({});
  // A study still queued (the runs were not stopped) ends cancelled; a running one cannot be
  // here, its worker holds the manager.
  std::vector<std::shared_ptr<StudyJob>> jobs;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, job] : active_) jobs.push_back(job);
  }
  for (const auto& job : jobs) {
    runs_.withdraw(job);
    job->cancel_ = true;
    {
      std::lock_guard lock(job->mutex_);
      if (!is_final(job->state_.status)) job->finish_locked(RunStatus::cancelled);
    }
    touch(job);
  }
  writer_.stop();
}

void StudyManager::recover() {
  next_id_ = std::max<std::uint64_t>(store_.next_study_id(), 1);
  WriteBatch batch;
  for (const StudyRecord& listed : store_.studies()) {
    next_id_ = std::max(next_id_, listed.id + 1);
    if (listed.final) {
      finished_.insert(listed.id);
      continue;
    }
    auto record = store_.load_study(listed.id);
    if (!record) continue;
    const std::uint64_t events = split_events(store_.study_part(listed.id, StudyPart::events)).size();
    // The stored documents say what was last known; only the status and the error change.
    json entry = json::parse(record->entry);
    json detail = json::parse(record->detail);
    const std::string was = record->status;
    const int completed = detail.value("completed", 0);
    const int failed = detail.value("failed", 0);
    const double progress = detail.value("progress", 0.0);
    entry["status"] = detail["status"] = to_string(RunStatus::interrupted);
    detail["finished"] = iso8601_utc(std::chrono::system_clock::now());
    detail["error"] = kInterruptedError;
    record->status = to_string(RunStatus::interrupted);
    record->final = true;
    record->entry = entry.dump();
    record->detail = detail.dump();
    StudyWrite write;
    write.record = *record;
    write.events.first = events + 1;
    write.events.items.push_back(format_event(
        events + 1, EventType::status, status_data(RunStatus::interrupted, progress, completed, failed)));
    write.events.items.push_back(format_event(
        events + 2, EventType::done, done_data(RunStatus::interrupted, completed, failed, kInterruptedError)));
    batch.studies.push_back(std::move(write));
    finished_.insert(listed.id);
    spdlog::warn("study {} was {} when the server stopped: now interrupted", listed.id, was);
  }
  batch.next_study_id = next_id_;
  store_.write(batch);
  enforce_cap();
}

std::shared_ptr<StudyJob> StudyManager::submit(const Study& study, std::optional<std::string> source_run) {
  std::shared_ptr<StudyJob> job;
  std::uint64_t number = 0;
  {
    std::lock_guard lock(mutex_);
    number = next_id_++;
    job = std::make_shared<StudyJob>(std::to_string(number), study, std::move(source_run),
                                     weak_from_this());
    {
      std::lock_guard job_lock(job->mutex_);
      job->events_.append(EventType::status, status_data(job->state_, study.trials));
    }
    active_.emplace(number, job);
  }
  try {
    runs_.submit_work(job);  // QueueFull, or the server is stopping
  } catch (...) {
    std::lock_guard lock(mutex_);
    active_.erase(number);
    throw;
  }
  // The study is in the store (and its id taken for good) before anyone hears of it.
  touch(job);
  if (!writer_.flush_and_wait()) {
    cancel(job);
    throw StoreError("cannot store the study in " + store_.location() + " (see the server log)");
  }
  spdlog::info("study {} queued: {} trials, {} variations{}", job->id(), study.trials,
               study.variations.size(), study.tune ? ", tuned" : "");
  return job;
}

std::shared_ptr<StudyJob> StudyManager::find(const std::string& id) const {
  const std::uint64_t number = parse_id(id);
  if (number == 0) return nullptr;
  {
    std::lock_guard lock(mutex_);
    if (auto it = active_.find(number); it != active_.end()) return it->second;
    for (const auto& job : recent_) {
      if (job->id() == id) return job;
    }
  }
  auto record = store_.load_study(number);
  if (!record) return nullptr;
  auto job = std::make_shared<StudyJob>(*record, split_events(store_.study_part(number, StudyPart::events)),
                                        store_.study_part(number, StudyPart::trials),
                                        store_.study_part(number, StudyPart::paths));
  std::lock_guard lock(mutex_);
  recent_.push_back(job);
  if (recent_.size() > kRecentStudies) recent_.pop_front();
  return job;
}

std::vector<StudyListing> StudyManager::list() const {
  auto records = store_.studies();
  std::lock_guard lock(mutex_);
  std::map<std::uint64_t, StudyListing> all;
  for (auto& record : records) all[record.id].entry = std::move(record.entry);
  for (const auto& [id, job] : active_) all[id].live = job;
  std::vector<StudyListing> out;
  out.reserve(all.size());
  for (auto it = all.rbegin(); it != all.rend(); ++it) out.push_back(std::move(it->second));
  return out;
}

bool StudyManager::cancel(const std::shared_ptr<StudyJob>& job) {
  runs_.withdraw(job);
  job->cancel_.store(true);
  {
    std::lock_guard job_lock(job->mutex_);
    if (is_final(job->state_.status)) return false;
    job->finish_locked(RunStatus::cancelled);
  }
  touch(job);
  spdlog::info("study {} cancelled", job->id());
  return true;
}

void StudyManager::execute(const std::shared_ptr<StudyJob>& job) {
  {
    std::lock_guard lock(job->mutex_);
    if (is_final(job->state_.status)) return;
    job->state_.status = RunStatus::running;
    job->state_.started = std::chrono::system_clock::now();
    job->events_.append(EventType::status, status_data(job->state_, job->study_.trials));
  }
  touch(job);
  spdlog::info("study {} running: {} trials", job->id(), job->study_.trials);
  StudyOptions options;
  options.pool = &runs_.pool();  // the runs' pool: a study and the runs share the cores
  options.cancel = &job->cancel_;
  options.path_trials = kStudyPathTrials;
  options.path_points = kStudyPathPoints;
  try {
    const bool complete = run_study(job->study_, options, [&](const TrialResult& trial) {
      ordered_json line = io::trial_to_json(job->study_, trial);
      std::string text = line.dump();
      std::string event_text = text;
      std::string path_entry;
      if (!trial.path.empty()) {
        const json path = io::path_to_json(trial.path);
        line["path"] = path;
        event_text = line.dump();
        path_entry = json{{"trial", trial.trial}, {"path", path}}.dump();
      }
      {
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
        job->lines_.push_back(std::move(text) + "\n");
        if (!path_entry.empty()) job->path_entries_.push_back(std::move(path_entry));
        ++job->state_.completed;
        if (trial.failed) ++job->state_.failed;
        job->events_.append(EventType::trial, event_text);
        const int percent = job->state_.completed * 100 / job->study_.trials;
        if (percent > job->reported_percent_) {
          job->reported_percent_ = percent;
          job->events_.append(EventType::status, status_data(job->state_, job->study_.trials));
        }
      }
      touch(job);
    });
    std::lock_guard lock(job->mutex_);
    if (!is_final(job->state_.status)) job->finish_locked(complete ? RunStatus::done : RunStatus::cancelled);
  } catch (const std::exception& e) {
    std::lock_guard lock(job->mutex_);
    job->state_.error = e.what();
    if (!is_final(job->state_.status)) job->finish_locked(RunStatus::failed);
  }
  touch(job);
  const StudySnapshot s = job->snapshot();
  spdlog::info("study {} {}: {} of {} trials, {} failed", job->id(), to_string(s.status), s.completed,
               job->study_.trials, s.failed);
}

// ---------------------------------------------------------------------------------------------
// The store writer's batches (BatchedWriter calls write_changes).

void StudyManager::touch(const std::shared_ptr<StudyJob>& job) {
  if (job->dirty_.exchange(true)) return;
  writer_.mark(parse_id(job->id()), job);
}

void StudyManager::write_changes(std::map<std::uint64_t, std::shared_ptr<StudyJob>> changed) {
  if (changed.empty()) return;
  WriteBatch batch;
  std::vector<bool> finals;
  batch.studies.reserve(changed.size());
  for (auto& [id, job] : changed) {
    job->dirty_ = false;  // before reading: a change from now on marks it again
    StudyWrite w;
    StudySnapshot state;
    {
      // One lock: the documents, events, lines and paths agree (every change is made under it).
      std::lock_guard lock(job->mutex_);
      state = job->state_;
      w.events.first = job->stored_events_ + 1;
      w.events.items = job->events_.events_after(job->stored_events_);
      w.trials.first = job->stored_lines_ + 1;
      w.trials.items.assign(job->lines_.begin() + static_cast<std::ptrdiff_t>(job->stored_lines_),
                            job->lines_.end());
      w.paths.first = job->stored_paths_ + 1;
      for (std::size_t i = job->stored_paths_; i < job->path_entries_.size(); ++i) {
        w.paths.items.push_back(job->path_entries_[i] + "\n");
      }
    }
    w.record.id = id;
    w.record.status = to_string(state.status);
    w.record.final = is_final(state.status);
    w.record.entry = views_.entry(*job, state);
    w.record.detail = views_.detail(*job, state);
    finals.push_back(w.record.final);
    batch.studies.push_back(std::move(w));
  }
  {
    std::lock_guard lock(mutex_);
    batch.next_study_id = next_id_;
  }
  batch.next_id = 0;  // max() with the stored value: unchanged
  try {
    store_.write(batch);
  } catch (...) {
    for (auto& [id, job] : changed) touch(job);
    throw;
  }
  bool any_final = false;
  std::size_t i = 0;
  for (auto& [id, job] : changed) {
    const StudyWrite& w = batch.studies[i];
    job->stored_events_ += w.events.items.size();
    job->stored_lines_ += w.trials.items.size();
    job->stored_paths_ += w.paths.items.size();
    if (finals[i]) {
      any_final = true;
      std::lock_guard lock(mutex_);
      finished_.insert(id);
      if (active_.erase(id) > 0) {
        recent_.push_back(job);
        if (recent_.size() > kRecentStudies) recent_.pop_front();
      }
    }
    ++i;
  }
  if (any_final) {
    enforce_cap();
    runs_.trim_store();  // --max-data-mb over runs and studies together
  }
}

void StudyManager::drop(std::vector<std::uint64_t> ids, const char* why) {
  if (ids.empty()) return;
  WriteBatch batch;
  batch.removed_studies = ids;
  {
    std::lock_guard lock(mutex_);
    batch.next_study_id = next_id_;
  }
  store_.write(batch);
  std::lock_guard lock(mutex_);
  for (std::uint64_t id : ids) {
    finished_.erase(id);
    spdlog::info("study {} dropped ({})", id, why);
  }
  recent_.erase(std::remove_if(recent_.begin(), recent_.end(),
                               [&](const std::shared_ptr<StudyJob>& job) {
                                 return std::find(ids.begin(), ids.end(), parse_id(job->id())) != ids.end();
                               }),
                recent_.end());
}

void StudyManager::enforce_cap() {
  std::vector<std::uint64_t> over;
  {
    std::lock_guard lock(mutex_);
    const auto cap = static_cast<std::size_t>(std::max(config_.max_finished_runs, 0));
    for (auto it = finished_.begin(); it != finished_.end() && finished_.size() - over.size() > cap; ++it) {
      over.push_back(*it);
    }
  }
  drop(std::move(over), "finished studies are capped by --max-finished");
}

bool StudyManager::drop_oldest() {
  std::uint64_t oldest = 0;
  {
    std::lock_guard lock(mutex_);
    if (finished_.empty()) return false;
    oldest = *finished_.begin();
  }
  drop({oldest}, "stored runs and studies are capped by --max-data-mb");
  return true;
}

}  // namespace cdnc::server
