// The one job table (job_table.hpp): recovery, lookups, the store writer's batches and the one
// retention policy; and what every job shares (job.hpp): statuses, cancel, changed.
#include "jobs/job_table.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <iterator>

#include "cdnc/io/json.hpp"
#include "integers.hpp"
#include "jobs/run_manager.hpp"
#include "jobs/study_manager.hpp"
#include "store/job_store.hpp"
#include "timestamp.hpp"

namespace cdnc::server {

using io::json;

// ---------------------------------------------------------------------------------------------
// Statuses and the Job base

const char* to_string(JobStatus status) {
  switch (status) {
    case JobStatus::queued: return "queued";
    case JobStatus::running: return "running";
    case JobStatus::done: return "done";
    case JobStatus::failed: return "failed";
    case JobStatus::cancelled: return "cancelled";
    case JobStatus::interrupted: return "interrupted";
  }
  return "unknown";
}

std::optional<JobStatus> job_status_from(const std::string& name) {
  for (JobStatus s : {JobStatus::queued, JobStatus::running, JobStatus::done, JobStatus::failed,
                      JobStatus::cancelled, JobStatus::interrupted}) {
    if (name == to_string(s)) return s;
  }
  return std::nullopt;
}

bool is_final(JobStatus status) {
  return status == JobStatus::done || status == JobStatus::failed ||
         status == JobStatus::cancelled || status == JobStatus::interrupted;
}

json interrupt_documents(std::string& entry, std::string& detail, const char* error) {
  json list_entry = json::parse(entry);
  json was = json::parse(detail);
  json now = was;
  list_entry["status"] = now["status"] = to_string(JobStatus::interrupted);
  now["finished"] = iso8601_utc(std::chrono::system_clock::now());
  now["error"] = error;
  entry = list_entry.dump();
  detail = now.dump();
  return was;
}

const char* noun(JobKind kind) { return kind == JobKind::run ? "run" : "study"; }
const char* plural(JobKind kind) { return kind == JobKind::run ? "runs" : "studies"; }

bool Job::cancel() {
  {
    std::lock_guard lock(mutex_);
    if (is_final(status_locked())) return false;
    cancel_ = true;
    finish_locked(JobStatus::cancelled);
  }
  cancelled_.notify_all();
  changed();
  return true;
}

void Job::changed() {
  if (table_) table_->touch(shared_from_this());
}

// ---------------------------------------------------------------------------------------------
// JobTable

namespace {

//! Finished jobs kept in memory after the store has them: runs, so that a client that just
//! watched a run finish reads its result without a trip to the store; fewer studies (a study's
//! lines can be megabytes).
constexpr std::size_t kRecent[kJobKinds] = {16, 4};
constexpr const char* kCapMessage[kJobKinds] = {"finished runs are capped by --max-finished",
                                                "finished studies are capped by --max-finished"};
constexpr const char* kInterruptedError[kJobKinds] = {
    "the server stopped before the run finished (it was killed or crashed)",
    "the server stopped before the study finished (it was killed or crashed)"};

JobKind kind_of_key(std::uint64_t key) { return static_cast<JobKind>(key & 1); }

}  // namespace

JobTable::JobTable(JobStore& store, RetentionLimits limits, std::chrono::milliseconds gather)
    : store_(store),
      limits_(limits),
      location_(store.location()),
      writer_([this](Changes changed) { write_changes(std::move(changed)); },
              [this](const std::exception& e) {
                spdlog::error("cannot write runs and studies to {}: {}", location_, e.what());
              },
              gather) {
  for (std::size_t k = 0; k < kJobKinds; ++k) kinds_[k].recent_cap = kRecent[k];
}

JobTable::~JobTable() { stop(); }

void JobTable::start() { writer_.start(); }
void JobTable::stop() { writer_.stop(); }

void JobTable::recover() {
  WriteBatch batch;
  // Runs: the store lists the unfinished ones.
  std::uint64_t next_run = std::max<std::uint64_t>(store_.next_id(), 1);
  for (std::uint64_t id : store_.unfinished()) {
    auto record = store_.load(id);
    if (!record) continue;
    const std::uint64_t events = store_.events(id).size();
    next_run = std::max(next_run, id + 1);
    const std::string was = record->status;
    const json stored = interrupt_documents(record->summary, record->detail, kInterruptedError[0])
                            .value("progress", json(0.0));
    const double progress = stored.is_number() ? stored.get<double>() : std::nan("");
    record->status = to_string(JobStatus::interrupted);
    record->final = true;
    RunWrite write{*record, {events + 1, {}}};
    write.events.items.push_back(format_event(events + 1, EventType::status,
                                              run_status_data(JobStatus::interrupted, progress)));
    write.events.items.push_back(format_event(events + 2, EventType::done,
                                              json{{"status", to_string(JobStatus::interrupted)},
                                                   {"mse", nullptr},
                                                   {"error", kInterruptedError[0]}}
                                                  .dump()));
    batch.runs.push_back(std::move(write));
    spdlog::warn("run {} was {} when the server stopped: now interrupted", id, was);
  }
  // Studies: every stored one is listed with whether it is final.
  std::uint64_t next_study = std::max<std::uint64_t>(store_.next_study_id(), 1);
  std::vector<std::uint64_t> finished_studies;
  for (const StudyRecord& listed : store_.studies()) {
    next_study = std::max(next_study, listed.id + 1);
    if (listed.final) {
      finished_studies.push_back(listed.id);
      continue;
    }
    auto record = store_.load_study(listed.id);
    if (!record) continue;
    const std::uint64_t events = split_events(store_.study_part(listed.id, StudyPart::events)).size();
    const std::string was = record->status;
    const json stored = interrupt_documents(record->entry, record->detail, kInterruptedError[1]);
    const int completed = stored.value("completed", 0);
    const int failed = stored.value("failed", 0);
    const double progress = stored.value("progress", 0.0);
    record->status = to_string(JobStatus::interrupted);
    record->final = true;
    StudyWrite write;
    write.record = *record;
    write.events.first = events + 1;
    write.events.items.push_back(format_event(
        events + 1, EventType::status,
        study_status_data(JobStatus::interrupted, progress, completed, failed)));
    write.events.items.push_back(format_event(
        events + 2, EventType::done,
        study_done_data(JobStatus::interrupted, completed, failed, kInterruptedError[1])));
    batch.studies.push_back(std::move(write));
    finished_studies.push_back(listed.id);
    spdlog::warn("study {} was {} when the server stopped: now interrupted", listed.id, was);
  }
  batch.next_id = next_run;
  batch.next_study_id = next_study;
  store_.write(batch);
  const std::vector<std::uint64_t> finished_runs = store_.finished();
  {
    std::lock_guard lock(mutex_);
    const std::vector<std::uint64_t>* finished[kJobKinds] = {&finished_runs, &finished_studies};
    const std::uint64_t next[kJobKinds] = {next_run, next_study};
    for (std::size_t i = 0; i < kJobKinds; ++i) {
      Kind& k = kinds_[i];
      k.next_id = std::max(k.next_id, next[i]);
      k.finished.insert(finished[i]->begin(), finished[i]->end());
      k.ended.insert(finished[i]->begin(), finished[i]->end());
      ended_changed_locked(k);
    }
  }
  enforce_retention();
  spdlog::info("runs kept in {}: {} finished, next id {}", location_, finished_runs.size(), next_run);
}

std::uint64_t JobTable::next_id(JobKind kind) const {
  std::lock_guard lock(mutex_);
  return kinds_[static_cast<std::size_t>(kind)].next_id;
}

void JobTable::ended_changed_locked(Kind& k) {
  const std::size_t cap = static_cast<std::size_t>(std::max(limits_.max_finished, 0));
  if (k.ended.size() <= cap) {
    k.keep_from = 0;
    return;
  }
  // The oldest ended.size() − cap are over: those below the first one kept.
  k.keep_from = *std::next(k.ended.begin(), static_cast<std::ptrdiff_t>(k.ended.size() - cap));
}

std::shared_ptr<Job> JobTable::find(JobKind kind, const std::string& id) const {
  const std::uint64_t number = parse_id(id);
  if (number == 0) return nullptr;
  Kind& k = kinds_[static_cast<std::size_t>(kind)];
  {
    std::lock_guard lock(mutex_);
    if (hidden_locked(k, number)) return nullptr;
    if (auto it = k.active.find(number); it != k.active.end()) return it->second;
    for (const auto& job : k.recent) {
      if (job->number() == number) return job;
    }
  }
  // Read outside the lock (the store's I/O); a job dropped meanwhile is not remembered: only an
  // id still finished here (drop() erases it after deleting the job) is.
  auto job = load(kind, number);
  if (!job) return nullptr;
  std::lock_guard lock(mutex_);
  if (!k.finished.count(number) || hidden_locked(k, number)) return nullptr;
  for (const auto& known : k.recent) {
    if (known->number() == number) return known;  // another lookup remembered it meanwhile
  }
  remember_locked(k, job);
  return job;
}

std::shared_ptr<Job> JobTable::load(JobKind kind, std::uint64_t number) const {
  if (kind == JobKind::run) {
    auto record = store_.load(number);
    if (!record) return nullptr;
    return std::make_shared<Run>(*record, store_.events(number));
  }
  auto record = store_.load_study(number);
  if (!record) return nullptr;
  return std::make_shared<StudyJob>(*record, split_events(store_.study_part(number, StudyPart::events)),
                                    store_.study_part(number, StudyPart::trials),
                                    store_.study_part(number, StudyPart::paths));
}

std::vector<std::shared_ptr<Job>> JobTable::active() const {
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<Job>> jobs;
  for (const Kind& k : kinds_) {
    for (const auto& [id, job] : k.active) jobs.push_back(job);
  }
  return jobs;
}

void JobTable::touch(const std::shared_ptr<Job>& job) {
  if (job->final()) {
    // Counted by --max-finished at once, before the writer stores its final state.
    std::lock_guard lock(mutex_);
    Kind& k = kinds_[static_cast<std::size_t>(job->job_kind())];
    if (k.active.count(job->number()) && k.ended.insert(job->number()).second) ended_changed_locked(k);
  }
  if (job->dirty_.exchange(true)) return;
  writer_.mark(key(job->job_kind(), job->number()), job);
}

void JobTable::write_changes(Changes changed) {
  if (changed.empty()) return;
  WriteBatch batch;
  std::vector<bool> finals;
  for (auto& [key, job] : changed) {
    job->dirty_ = false;  // before reading: a change from now on marks it again
    finals.push_back(job->add_changes(batch));
  }
  batch.next_id = next_id(JobKind::run);
  batch.next_study_id = next_id(JobKind::study);
  try {
    store_.write(batch);
  } catch (...) {
    // Nothing was written: every job is written whole on the next try.
    for (auto& [key, job] : changed) touch(job);
    throw;
  }
  bool any_final = false;
  std::size_t i = 0;
  for (auto& [key, job] : changed) {
    job->stored(batch);
    if (finals[i]) {
      any_final = true;
      std::lock_guard lock(mutex_);
      Kind& k = kinds_[static_cast<std::size_t>(kind_of_key(key))];
      k.finished.insert(job->number());
      if (k.ended.insert(job->number()).second) ended_changed_locked(k);
      if (k.active.erase(job->number()) > 0) remember_locked(k, job);
    }
    ++i;
  }
  if (any_final) enforce_retention();
}

void JobTable::enforce_retention() {
  // --max-finished, per kind: the ids over the cap whose final state is stored (the others are
  // dropped once it is).
  for (std::size_t i = 0; i < kJobKinds; ++i) {
    std::vector<std::uint64_t> over;
    {
      std::lock_guard lock(mutex_);
      const Kind& k = kinds_[i];
      for (auto it = k.ended.begin(); it != k.ended.end() && *it < k.keep_from; ++it) {
        if (k.finished.count(*it)) over.push_back(*it);
      }
    }
    drop(static_cast<JobKind>(i), std::move(over), kCapMessage[i]);
  }
  // --max-data-mb over both: the oldest finished study goes first (README, "Robustness
  // studies"), then the oldest finished run.
  while (limits_.max_data_bytes > 0 && store_.data_bytes() > limits_.max_data_bytes) {
    std::uint64_t oldest = 0;
    JobKind kind = JobKind::study;
    {
      std::lock_guard lock(mutex_);
      for (JobKind candidate : {JobKind::study, JobKind::run}) {
        const Kind& k = kinds_[static_cast<std::size_t>(candidate)];
        if (!k.finished.empty()) {
          oldest = *k.finished.begin();
          kind = candidate;
          break;
        }
      }
    }
    if (oldest == 0) break;
    drop(kind, {oldest},
         kind == JobKind::study ? "stored runs and studies are capped by --max-data-mb"
                                : "stored runs are capped by --max-data-mb");
  }
}

void JobTable::drop(JobKind kind, std::vector<std::uint64_t> ids, const char* why) {
  if (ids.empty()) return;
  WriteBatch batch;
  batch.next_id = next_id(JobKind::run);
  batch.next_study_id = next_id(JobKind::study);
  (kind == JobKind::run ? batch.removed : batch.removed_studies) = ids;
  store_.write(batch);
  std::lock_guard lock(mutex_);
  Kind& k = kinds_[static_cast<std::size_t>(kind)];
  for (std::uint64_t id : ids) {
    k.finished.erase(id);
    k.ended.erase(id);
    k.active.erase(id);
    spdlog::info("{} {} dropped ({})", noun(kind), id, why);
  }
  ended_changed_locked(k);
  k.recent.erase(std::remove_if(k.recent.begin(), k.recent.end(),
                                [&](const std::shared_ptr<Job>& job) {
                                  return std::find(ids.begin(), ids.end(), job->number()) != ids.end();
                                }),
                 k.recent.end());
}

void JobTable::remember_locked(Kind& k, std::shared_ptr<Job> job) const {
  k.recent.push_back(std::move(job));
  if (k.recent.size() > k.recent_cap) k.recent.pop_front();
}

}  // namespace cdnc::server
