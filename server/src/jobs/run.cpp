// One run: its status, configuration, result and event log (run_manager.hpp's Run), and the
// status names. The manager that queues and executes runs is run_manager.cpp.
#include "jobs/run_manager.hpp"

#include <cmath>

#include "cdnc/io/json.hpp"
#include "store/job_store.hpp"
#include "timestamp.hpp"

namespace cdnc::server {

using io::json;

void validate_realtime_factor(double factor, const Config& config) {
  if (!std::isfinite(factor) || factor < 0 || factor > kMaxRealtimeFactor) {
    throw ConfigError("realtime_factor",
                      "realtime_factor must be a finite number in [0, " +
                          std::to_string(static_cast<int>(kMaxRealtimeFactor)) + "], got " +
                          json(factor).dump());
  }
  if (factor > 0 && config.trajectory.duration / factor > kMaxPacedSeconds) {
    throw ConfigError("realtime_factor",
                      "trajectory.duration / realtime_factor must be at most " +
                          std::to_string(static_cast<int>(kMaxPacedSeconds)) +
                          " s of wall time, got " +
                          json(config.trajectory.duration / factor).dump() + " s");
  }
}

// ---------------------------------------------------------------------------------------------
// Run

Run::Run(std::uint64_t number, Config config, double realtime_factor, std::optional<std::uint64_t> group,
         std::string label, const RunViews& views, RunFigures& figures)
    : Job(JobKind::run, number),
      config_(std::move(config)),
      realtime_factor_(realtime_factor),
      group_(group),
      label_(std::move(label)),
      views_(&views),
      figures_(&figures) {
  state_.id = id();
  state_.created = std::chrono::system_clock::now();
  std::lock_guard lock(mutex_);
  publish_status_locked();
}

Run::Run(const RunRecord& record, std::vector<std::string> events)
    : Job(JobKind::run, record.id, std::move(events)),
      realtime_factor_(0),
      stored_(std::make_shared<const RunRecord>(record)) {
  state_.id = id();
  state_.status = job_status_from(record.status).value_or(JobStatus::interrupted);
  stored_events_ = events_.size();
  stored_result_ = true;
}

Run::~Run() = default;

std::optional<std::string> Run::result_document() const {
  if (stored_) return stored_->result;
  auto result = this->result();
  if (!result) return std::nullopt;
  return io::result_to_json(*result).dump();
}

std::optional<std::string> Run::result_csv() const {
  if (stored_) return stored_->csv;
  auto result = this->result();
  if (!result) return std::nullopt;
  return io::samples_to_csv(result->samples, result->columns);
}

RunSnapshot Run::snapshot() const {
  std::lock_guard lock(mutex_);
  return state_;
}

std::shared_ptr<const TuningResult> Run::result() const {
  std::lock_guard lock(mutex_);
  return state_.status == JobStatus::done ? result_ : nullptr;
}

void Run::publish_locked(EventType type, const std::string& data) {
  if (is_final(state_.status)) return;
  events_.append(type, data);
}

std::string run_status_data(JobStatus status, double progress) {
  return json{{"status", to_string(status)}, {"progress", io::number_or_null(progress)}}.dump();
}

void Run::publish_status_locked() {
  events_.append(EventType::status, run_status_data(state_.status, state_.progress));
}

void Run::finish_locked(JobStatus status) {
  state_.status = status;
  state_.finished = std::chrono::system_clock::now();
  if (status == JobStatus::done) state_.progress = 1.0;
  json done{{"status", to_string(status)},
            {"mse", state_.mse ? io::number_or_null(*state_.mse) : json(nullptr)},
            {"metrics", state_.metrics ? io::metrics_to_json(*state_.metrics) : json(nullptr)},
            {"warnings", io::warnings_to_json(state_.warnings)}};
  if (!state_.error.empty()) done["error"] = state_.error;
  events_.close(run_status_data(state_.status, state_.progress), done.dump());
}

// ---------------------------------------------------------------------------------------------
// What a run writes to the store (the job table's writer thread)

bool Run::add_changes(WriteBatch& batch) {
  RunWrite w;
  const RunSnapshot state = snapshot();
  w.record.id = number();
  w.record.status = to_string(state.status);
  w.record.final = is_final(state.status);
  w.record.summary = views_->summary(*this);
  w.record.detail = views_->detail(*this);
  // A final status is set and the log closed under one lock: the events read now are all.
  w.events.first = stored_events_ + 1;
  w.events.items = events_.events_after(stored_events_);
  if (state.status == JobStatus::done && !stored_result_) {
    w.record.result = result_document();
    w.record.csv = result_csv();
  }
  batch_index_ = batch.runs.size();
  batch.runs.push_back(std::move(w));
  return is_final(state.status);
}

void Run::stored(const WriteBatch& batch) {
  const RunWrite& w = batch.runs[batch_index_];
  stored_events_ += w.events.items.size();
  events_.mark_stored(stored_events_);  // now they may be sent
  if (w.record.result) stored_result_ = true;
}

}  // namespace cdnc::server
