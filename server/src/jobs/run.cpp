// One run: its status, configuration, result and event log (run_manager.hpp's Run), and the
// status names. The manager that queues and executes runs is run_manager.cpp.
#include "jobs/run_manager.hpp"

#include <cmath>

#include "cdnc/io/json.hpp"
#include "store/job_store.hpp"
#include "timestamp.hpp"

namespace cdnc::server {

using io::json;

const char* to_string(RunStatus status) {
  switch (status) {
    case RunStatus::queued: return "queued";
    case RunStatus::running: return "running";
    case RunStatus::done: return "done";
    case RunStatus::failed: return "failed";
    case RunStatus::cancelled: return "cancelled";
    case RunStatus::interrupted: return "interrupted";
  }
  return "unknown";
}

std::optional<RunStatus> run_status_from(const std::string& name) {
  for (RunStatus s : {RunStatus::queued, RunStatus::running, RunStatus::done, RunStatus::failed,
                      RunStatus::cancelled, RunStatus::interrupted}) {
    if (name == to_string(s)) return s;
  }
  return std::nullopt;
}

bool is_final(RunStatus status) {
  return status == RunStatus::done || status == RunStatus::failed ||
         status == RunStatus::cancelled || status == RunStatus::interrupted;
}

json interrupt_documents(std::string& entry, std::string& detail, const char* error) {
  json list_entry = json::parse(entry);
  json was = json::parse(detail);
  json now = was;
  list_entry["status"] = now["status"] = to_string(RunStatus::interrupted);
  now["finished"] = iso8601_utc(std::chrono::system_clock::now());
  now["error"] = error;
  entry = list_entry.dump();
  detail = now.dump();
  return was;
}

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

Run::Run(std::string id, Config config, double realtime_factor, std::optional<std::uint64_t> group,
         std::string label)
    : id_(std::move(id)),
      config_(std::move(config)),
      realtime_factor_(realtime_factor),
      group_(group),
      label_(std::move(label)) {
  state_.id = id_;
  state_.created = std::chrono::system_clock::now();
}

Run::Run(const RunRecord& record, std::vector<std::string> events)
    : id_(std::to_string(record.id)),
      realtime_factor_(0),
      events_(std::move(events)),
      stored_(std::make_shared<const RunRecord>(record)) {
  state_.id = id_;
  state_.status = run_status_from(record.status).value_or(RunStatus::interrupted);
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
  return state_.status == RunStatus::done ? result_ : nullptr;
}

void Run::publish_locked(EventType type, const std::string& data) {
  if (is_final(state_.status)) return;
  events_.append(type, data);
}

std::string run_status_data(RunStatus status, double progress) {
  return json{{"status", to_string(status)}, {"progress", io::number_or_null(progress)}}.dump();
}

void Run::publish_status_locked() {
  events_.append(EventType::status, run_status_data(state_.status, state_.progress));
}

void Run::finish_locked(RunStatus status) {
  state_.status = status;
  state_.finished = std::chrono::system_clock::now();
  if (status == RunStatus::done) state_.progress = 1.0;
  json done{{"status", to_string(status)},
            {"mse", state_.mse ? io::number_or_null(*state_.mse) : json(nullptr)},
            {"metrics", state_.metrics ? io::metrics_to_json(*state_.metrics) : json(nullptr)},
            {"warnings", io::warnings_to_json(state_.warnings)}};
  if (!state_.error.empty()) done["error"] = state_.error;
  events_.close(run_status_data(state_.status, state_.progress), done.dump());
}

}  // namespace cdnc::server
