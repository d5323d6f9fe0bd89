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

//! Finished studies kept in memory after the store has them (a study's lines can be megabytes).
constexpr std::size_t kRecentStudies = 4;
constexpr const char* kInterruptedError =
    "the server stopped before the study finished (it was killed or crashed)";
constexpr const char* kCapMessage = "finished studies are capped by --max-finished";
constexpr const char* kDataCapMessage = "stored runs and studies are capped by --max-data-mb";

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

}  // namespace

// ---------------------------------------------------------------------------------------------
// StudyJob

namespace {
std::vector<Warning> joined(std::vector<Warning> first, const std::vector<Warning>& then) {
  first.insert(first.end(), then.begin(), then.end());
  return first;
}
}  // namespace

StudyJob::StudyJob(std::string id, Study study, std::optional<std::string> source_run,
                   std::weak_ptr<StudyManager> manager, std::vector<Warning> notes)
    : id_(std::move(id)),
      study_(std::move(study)),
      base_warnings_(joined(std::move(notes), make_run_grid(study_.base).warnings)),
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

void StudyJob::execute(TaskPool& pool) {
  if (auto manager = manager_.lock()) manager->execute(shared_from_this(), pool);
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

StudyManager::StudyManager(const ServerConfig& config, RunManager& runs, JobStore& store, StudyViews views)
    : config_(resolved(config)),
      runs_(runs),
      store_(store),
      views_(std::move(views)),
      table_(store_, config_.max_finished_runs, table_hooks()) {
  recover();
  table_.start();
  // Under --max-data-mb the oldest finished study goes before any run.
  runs_.set_data_trimmer([this] { return table_.drop_oldest(kDataCapMessage); });
}

StudyManager::~StudyManager() {
  runs_.set_data_trimmer({});
  // A study still queued (the runs were not stopped) ends cancelled; a running one cannot be
  // here, its worker holds the manager.
  for (const auto& job : table_.active()) {
    runs_.withdraw(job);
    job->cancel_ = true;
    {
      std::lock_guard lock(job->mutex_);
      if (!is_final(job->state_.status)) job->finish_locked(RunStatus::cancelled);
    }
    table_.touch(job);
  }
  table_.stop();
}

void StudyManager::recover() {
  std::uint64_t next_id = std::max<std::uint64_t>(store_.next_study_id(), 1);
  std::vector<std::uint64_t> finished;
  WriteBatch batch;
  for (const StudyRecord& listed : store_.studies()) {
    next_id = std::max(next_id, listed.id + 1);
    if (listed.final) {
      finished.push_back(listed.id);
      continue;
    }
    auto record = store_.load_study(listed.id);
    if (!record) continue;
    const std::uint64_t events = split_events(store_.study_part(listed.id, StudyPart::events)).size();
    const std::string was = record->status;
    const json stored = interrupt_documents(record->entry, record->detail, kInterruptedError);
    const int completed = stored.value("completed", 0);
    const int failed = stored.value("failed", 0);
    const double progress = stored.value("progress", 0.0);
    record->status = to_string(RunStatus::interrupted);
    record->final = true;
    StudyWrite write;
    write.record = *record;
    write.events.first = events + 1;
    write.events.items.push_back(format_event(
        events + 1, EventType::status, status_data(RunStatus::interrupted, progress, completed, failed)));
    write.events.items.push_back(format_event(
        events + 2, EventType::done, done_data(RunStatus::interrupted, completed, failed, kInterruptedError)));
    batch.studies.push_back(std::move(write));
    finished.push_back(listed.id);
    spdlog::warn("study {} was {} when the server stopped: now interrupted", listed.id, was);
  }
  batch.next_study_id = next_id;
  store_.write(batch);
  table_.recovered(next_id, finished);
  table_.enforce_cap(kCapMessage);
}

std::shared_ptr<StudyJob> StudyManager::submit(const Study& study, std::optional<std::string> source_run,
                                               std::vector<Warning> notes) {
  std::uint64_t number = 0;
  auto job = table_.add([&](std::uint64_t id) {
    number = id;
    auto made = std::make_shared<StudyJob>(std::to_string(id), study, std::move(source_run),
                                           weak_from_this(), std::move(notes));
    std::lock_guard job_lock(made->mutex_);
    made->events_.append(EventType::status, status_data(made->state_, study.trials));
    return made;
  });
  try {
    runs_.submit_work(job);  // QueueFull, or the server is stopping
  } catch (...) {
    table_.forget(number);
    throw;
  }
  // The study is in the store (and its id taken for good) before anyone hears of it.
  table_.touch(job);
  if (!table_.flush()) {
    cancel(job);
    throw StoreError("cannot store the study in " + store_.location() + " (see the server log)");
  }
  spdlog::info("study {} queued: {} trials, {} variations{}", job->id(), study.trials,
               study.variations.size(), study.tune ? ", tuned" : "");
  return job;
}

std::shared_ptr<StudyJob> StudyManager::find(const std::string& id) const { return table_.find(id); }

std::vector<StudyListing> StudyManager::list() const {
  auto records = store_.studies();
  std::map<std::uint64_t, StudyListing> all;
  for (auto& record : records) all[record.id].entry = std::move(record.entry);
  table_.read([&](const JobTable<StudyJob>::Changes& active, const std::vector<std::uint64_t>&) {
    for (const auto& [id, job] : active) all[id].live = job;
  });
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
  table_.touch(job);
  // Streams send only stored events: store the final ones now, not a batch later (a stopping
  // server gives its streams a moment to end).
  table_.flush();
  spdlog::info("study {} cancelled", job->id());
  return true;
}

void StudyManager::execute(const std::shared_ptr<StudyJob>& job, TaskPool& pool) {
  {
    std::lock_guard lock(job->mutex_);
    if (is_final(job->state_.status)) return;
    job->state_.status = RunStatus::running;
    job->state_.started = std::chrono::system_clock::now();
    job->events_.append(EventType::status, status_data(job->state_, job->study_.trials));
  }
  table_.touch(job);
  spdlog::info("study {} running: {} trials", job->id(), job->study_.trials);
  StudyOptions options;
  options.pool = &pool;  // the runs' pool: a study and the runs share the cores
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
      table_.touch(job);
    });
    std::lock_guard lock(job->mutex_);
    if (!is_final(job->state_.status)) job->finish_locked(complete ? RunStatus::done : RunStatus::cancelled);
  } catch (const std::exception& e) {
    std::lock_guard lock(job->mutex_);
    job->state_.error = e.what();
    if (!is_final(job->state_.status)) job->finish_locked(RunStatus::failed);
  }
  table_.touch(job);
  const StudySnapshot s = job->snapshot();
  spdlog::info("study {} {}: {} of {} trials, {} failed", job->id(), to_string(s.status), s.completed,
               job->study_.trials, s.failed);
}

// ---------------------------------------------------------------------------------------------
// How a study is written to the store and read back (the job table's hooks).

JobTable<StudyJob>::Hooks StudyManager::table_hooks() {
  JobTable<StudyJob>::Hooks hooks;
  hooks.noun = "study";
  hooks.plural = "studies";
  hooks.ids = kStudyIds;
  hooks.recent = kRecentStudies;
  hooks.add_changes = [this](WriteBatch& batch, std::uint64_t id, StudyJob& job) {
    StudyWrite w;
    StudySnapshot state;
    {
      // One lock: the documents, events, lines and paths agree (every change is made under it).
      std::lock_guard lock(job.mutex_);
      state = job.state_;
      w.events.first = job.stored_events_ + 1;
      w.events.items = job.events_.events_after(job.stored_events_);
      w.trials.first = job.stored_lines_ + 1;
      w.trials.items.assign(job.lines_.begin() + static_cast<std::ptrdiff_t>(job.stored_lines_),
                            job.lines_.end());
      w.paths.first = job.stored_paths_ + 1;
      for (std::size_t i = job.stored_paths_; i < job.path_entries_.size(); ++i) {
        w.paths.items.push_back(job.path_entries_[i] + "\n");
      }
    }
    w.record.id = id;
    w.record.status = to_string(state.status);
    w.record.final = is_final(state.status);
    w.record.entry = views_.entry(job, state);
    w.record.detail = views_.detail(job, state);
    const bool final = w.record.final;
    batch.studies.push_back(std::move(w));
    return final;
  };
  hooks.stored = [](const WriteBatch& batch, std::size_t index, StudyJob& job) {
    const StudyWrite& w = batch.studies[index];
    job.stored_events_ += w.events.items.size();
    job.events_.mark_stored(job.stored_events_);  // now they may be sent
    job.stored_lines_ += w.trials.items.size();
    job.stored_paths_ += w.paths.items.size();
  };
  hooks.load = [this](std::uint64_t id) -> std::shared_ptr<StudyJob> {
    auto record = store_.load_study(id);
    if (!record) return nullptr;
    return std::make_shared<StudyJob>(*record, split_events(store_.study_part(id, StudyPart::events)),
                                      store_.study_part(id, StudyPart::trials),
                                      store_.study_part(id, StudyPart::paths));
  };
  // Streams send only stored events: a batch gathers no longer than a stream would
  // (--event-interval, at most the writer's 100 ms).
  hooks.gather = std::min(config_.event_interval, std::chrono::milliseconds{100});
  hooks.is_final = [](const StudyJob& job) { return is_final(job.snapshot().status); };
  hooks.hide_at_once = false;
  hooks.after_final = [this] {
    table_.enforce_cap(kCapMessage);
    runs_.trim_store();  // --max-data-mb over runs and studies together
  };
  return hooks;
}

}  // namespace cdnc::server
