// The study manager (study_manager.hpp): a study's submission, its execution on a run worker and
// the trial lines, paths and events it records.
#include "jobs/study_manager.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "cdnc/io/json.hpp"
#include "cdnc/io/study_json.hpp"

namespace cdnc::server {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

std::string status_data(const StudySnapshot& s, int trials) {
  return study_status_data(s.status, trials > 0 ? static_cast<double>(s.completed) / trials : 0.0,
                           s.completed, s.failed);
}

}  // namespace

std::string study_status_data(JobStatus status, double progress, int completed, int failed) {
  return json{{"status", to_string(status)},
              {"progress", progress},
              {"completed", completed},
              {"failed", failed}}
      .dump();
}

std::string study_done_data(JobStatus status, int completed, int failed, const std::string& error) {
  json done{{"status", to_string(status)}, {"completed", completed}, {"failed", failed}};
  if (!error.empty()) done["error"] = error;
  return done.dump();
}

// ---------------------------------------------------------------------------------------------
// StudyJob

namespace {
std::vector<Warning> joined(std::vector<Warning> first, const std::vector<Warning>& then) {
  first.insert(first.end(), then.begin(), then.end());
  return first;
}
}  // namespace

StudyJob::StudyJob(std::uint64_t number, Study study, std::optional<std::string> source_run,
                   std::shared_ptr<const StudyViews> views, std::vector<Warning> notes)
    : Job(JobKind::study, number),
      study_(std::move(study)),
      base_warnings_(joined(std::move(notes), make_run_grid(study_.base).warnings)),
      source_run_(std::move(source_run)),
      views_(std::move(views)) {
  state_.id = id();
  state_.created = std::chrono::system_clock::now();
  std::lock_guard lock(mutex_);
  events_.append(EventType::status, status_data(state_, study_.trials));
}

StudyJob::StudyJob(const StudyRecord& record, std::vector<std::string> events, std::string trial_lines,
                   const std::string& paths)
    : Job(JobKind::study, record.id, std::move(events)),
      stored_(std::make_shared<const StudyRecord>(record)) {
  state_.id = id();
  state_.status = job_status_from(record.status).value_or(JobStatus::interrupted);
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

void StudyJob::finish_locked(JobStatus status) {
  state_.status = status;
  state_.finished = std::chrono::system_clock::now();
  if (status == JobStatus::done) {
    std::vector<std::string> fields;
    for (const Variation& v : study_.variations) fields.emplace_back(to_string(v.field));
    state_.summary = std::make_shared<const ordered_json>(io::summary_to_json(summarize(fields, records_)));
  }
  // Only the summary needed them; a finished study keeps its lines for the API.
  records_.clear();
  records_.shrink_to_fit();
  events_.close(status_data(state_, study_.trials),
                study_done_data(status, state_.completed, state_.failed, state_.error));
}

// ---------------------------------------------------------------------------------------------
// A study on a worker

void StudyJob::execute(TaskPool& pool) {
  {
    std::lock_guard lock(mutex_);
    if (is_final(state_.status)) return;
    state_.status = JobStatus::running;
    state_.started = std::chrono::system_clock::now();
    events_.append(EventType::status, status_data(state_, study_.trials));
  }
  changed();
  spdlog::info("study {} running: {} trials", id(), study_.trials);
  StudyOptions options;
  options.pool = &pool;  // the runs' pool: a study and the runs share the cores
  options.cancel = &cancel_;
  options.path_trials = kStudyPathTrials;
  options.path_points = kStudyPathPoints;
  try {
    const bool complete = run_study(study_, options, [&](const TrialResult& trial) { record_trial(trial); });
    std::lock_guard lock(mutex_);
    if (!is_final(state_.status)) finish_locked(complete ? JobStatus::done : JobStatus::cancelled);
  } catch (const std::exception& e) {
    std::lock_guard lock(mutex_);
    state_.error = e.what();
    if (!is_final(state_.status)) finish_locked(JobStatus::failed);
  }
  changed();
  const StudySnapshot s = snapshot();
  spdlog::info("study {} {}: {} of {} trials, {} failed", id(), to_string(s.status), s.completed,
               study_.trials, s.failed);
}

void StudyJob::record_trial(const TrialResult& trial) {
  ordered_json line = io::trial_to_json(study_, trial);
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
    std::lock_guard lock(mutex_);
    if (is_final(state_.status)) return;
    TrialRecord record;
    record.trial = trial.trial;
    record.values = trial.values;
    record.failed = trial.failed;
    for (std::size_t m = 0; m < kMetricNames.size(); ++m) {
      record.metrics[m] = metric_value(trial.metrics, static_cast<int>(m));
    }
    records_.push_back(std::move(record));
    lines_.push_back(std::move(text) + "\n");
    if (!path_entry.empty()) path_entries_.push_back(std::move(path_entry));
    ++state_.completed;
    if (trial.failed) ++state_.failed;
    events_.append(EventType::trial, event_text);
    const int percent = state_.completed * 100 / study_.trials;
    if (percent > reported_percent_) {
      reported_percent_ = percent;
      events_.append(EventType::status, status_data(state_, study_.trials));
    }
  }
  changed();
}

// ---------------------------------------------------------------------------------------------
// What a study writes to the store (the job table's writer thread)

bool StudyJob::add_changes(WriteBatch& batch) {
  StudyWrite w;
  StudySnapshot state;
  {
    // One lock: the documents, events, lines and paths agree (every change is made under it).
    std::lock_guard lock(mutex_);
    state = state_;
    w.events.first = stored_events_ + 1;
    w.events.items = events_.events_after(stored_events_);
    w.trials.first = stored_lines_ + 1;
    w.trials.items.assign(lines_.begin() + static_cast<std::ptrdiff_t>(stored_lines_), lines_.end());
    w.paths.first = stored_paths_ + 1;
    for (std::size_t i = stored_paths_; i < path_entries_.size(); ++i) {
      w.paths.items.push_back(path_entries_[i] + "\n");
    }
  }
  w.record.id = number();
  w.record.status = to_string(state.status);
  w.record.final = is_final(state.status);
  w.record.entry = views_->entry(*this, state);
  w.record.detail = views_->detail(*this, state);
  const bool final = w.record.final;
  batch_index_ = batch.studies.size();
  batch.studies.push_back(std::move(w));
  return final;
}

void StudyJob::stored(const WriteBatch& batch) {
  const StudyWrite& w = batch.studies[batch_index_];
  stored_events_ += w.events.items.size();
  events_.mark_stored(stored_events_);  // now they may be sent
  stored_lines_ += w.trials.items.size();
  stored_paths_ += w.paths.items.size();
}

// ---------------------------------------------------------------------------------------------
// StudyManager

StudyManager::StudyManager(RunManager& runs, JobStore& store, StudyViews views)
    : runs_(runs), store_(store), views_(std::make_shared<const StudyViews>(std::move(views))) {}

std::shared_ptr<StudyJob> StudyManager::submit(const Study& study, std::optional<std::string> source_run,
                                               std::vector<Warning> notes) {
  // Stored, then queued, as a run is (RunManager::submit_jobs).
  auto job = runs_.submit_jobs(JobKind::study, 1, [&](std::uint64_t number) {
                    return std::make_shared<StudyJob>(number, study, std::move(source_run), views_,
                                                      std::move(notes));
                  }).front();
  spdlog::info("study {} queued: {} trials, {} variations{}", job->id(), study.trials,
               study.variations.size(), study.tune ? ", tuned" : "");
  return job;
}

std::shared_ptr<StudyJob> StudyManager::find(const std::string& id) const {
  return std::static_pointer_cast<StudyJob>(runs_.jobs().find(JobKind::study, id));
}

std::vector<StudyListing> StudyManager::list() const {
  auto records = store_.studies();
  std::map<std::uint64_t, StudyListing> all;
  for (auto& record : records) all[record.id].entry = std::move(record.entry);
  runs_.jobs().read(JobKind::study, [&](const JobTable::Active& active, auto hidden) {
    for (const auto& [id, job] : active) all[id].live = std::static_pointer_cast<StudyJob>(job);
    // The finished studies beyond --max-finished are hidden from the list as from a lookup.
    for (auto it = all.begin(); it != all.end();) it = hidden(it->first) ? all.erase(it) : std::next(it);
  });
  std::vector<StudyListing> out;
  out.reserve(all.size());
  for (auto it = all.rbegin(); it != all.rend(); ++it) out.push_back(std::move(it->second));
  return out;
}

}  // namespace cdnc::server
