#include "cdnc/server/run_manager.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <cmath>

#include "cdnc/io/json.hpp"

namespace cdnc::server {

namespace {

using Clock = std::chrono::steady_clock;
using io::json;

double seconds_between(std::chrono::system_clock::time_point from,
                       std::chrono::system_clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

}  // namespace

const char* to_string(RunStatus status) {
  switch (status) {
    case RunStatus::queued: return "queued";
    case RunStatus::running: return "running";
    case RunStatus::done: return "done";
    case RunStatus::failed: return "failed";
    case RunStatus::cancelled: return "cancelled";
  }
  return "unknown";
}

bool is_final(RunStatus status) {
  return status == RunStatus::done || status == RunStatus::failed ||
         status == RunStatus::cancelled;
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

Run::Run(std::string id, Config config, double realtime_factor, std::optional<std::uint64_t> group)
    : id_(std::move(id)), config_(std::move(config)), realtime_factor_(realtime_factor), group_(group) {
  state_.id = id_;
  state_.created = std::chrono::system_clock::now();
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

namespace {
std::string status_data(const RunSnapshot& state) {
  return json{{"status", to_string(state.status)}, {"progress", state.progress}}.dump();
}
}  // namespace

void Run::publish_status_locked() { events_.append(EventType::status, status_data(state_)); }

void Run::finish_locked(RunStatus status) {
  state_.status = status;
  state_.finished = std::chrono::system_clock::now();
  if (status == RunStatus::done) state_.progress = 1.0;
  json done{{"status", to_string(status)},
            {"mse", state_.mse ? io::number_or_null(*state_.mse) : json(nullptr)},
            {"metrics", state_.metrics ? io::metrics_to_json(*state_.metrics) : json(nullptr)}};
  if (!state_.error.empty()) done["error"] = state_.error;
  events_.close(status_data(state_), done.dump());
}

// ---------------------------------------------------------------------------------------------
// RunManager

RunManager::RunManager(const ServerConfig& config) : config_(resolved(config)) {
  workers_.reserve(static_cast<std::size_t>(config_.max_concurrent_runs));
  for (int i = 0; i < config_.max_concurrent_runs; ++i) workers_.emplace_back([this] { work(); });
}

RunManager::~RunManager() { stop(); }

std::shared_ptr<Run> RunManager::submit(const Config& config, double realtime_factor) {
  return submit_group_impl({config}, realtime_factor, false).front();
}

std::vector<std::shared_ptr<Run>> RunManager::submit_group(const std::vector<Config>& configs,
                                                           double realtime_factor) {
  return submit_group_impl(configs, realtime_factor, true);
}

std::vector<std::shared_ptr<Run>> RunManager::submit_group_impl(const std::vector<Config>& configs,
                                                                double realtime_factor,
                                                                bool grouped) {
  std::vector<std::shared_ptr<Run>> runs;
  {
    std::lock_guard lock(mutex_);
    if (stopping_) throw std::runtime_error("the server is shutting down");
    if (static_cast<int>(queue_.size() + configs.size()) > config_.max_queued_runs) {
      throw QueueFull("too many queued runs (at most " + std::to_string(config_.max_queued_runs) +
                      (configs.size() > 1 ? ", and this group needs " + std::to_string(configs.size()) : std::string()) +
                      "); try again when one has started");
    }
    const std::optional<std::uint64_t> group =
        grouped ? std::optional<std::uint64_t>(next_group_++) : std::nullopt;
    for (const Config& config : configs) {
      const std::uint64_t number = next_id_++;
      auto run = std::make_shared<Run>(std::to_string(number), config, realtime_factor, group);
      {
        std::lock_guard run_lock(run->mutex_);
        run->publish_status_locked();
      }
      runs_.emplace(number, run);
      queue_.push_back(run);
      runs.push_back(run);
    }
  }
  for (const auto& run : runs) {
    queued_.notify_one();
    const Config& config = run->config();
    spdlog::info("run {} queued ({}, {}, {} particles, {} iterations, {} samples, realtime_factor {}{})",
                 run->id(), to_string(config.controller.kind), to_string(config.tuning.mode),
                 config.pso.particles, config.pso.iterations, sample_count(config), realtime_factor,
                 run->group() ? fmt::format(", group {}", *run->group()) : std::string());
  }
  return runs;
}

std::shared_ptr<Run> RunManager::find(const std::string& id) const {
  std::uint64_t number = 0;
  const auto* end = id.data() + id.size();
  auto [ptr, ec] = std::from_chars(id.data(), end, number);
  if (id.empty() || ec != std::errc() || ptr != end || id[0] == '0') return nullptr;
  std::lock_guard lock(mutex_);
  auto it = runs_.find(number);
  return it == runs_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<Run>> RunManager::list() const {
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<Run>> runs;
  runs.reserve(runs_.size());
  for (auto it = runs_.rbegin(); it != runs_.rend(); ++it) runs.push_back(it->second);
  return runs;
}

bool RunManager::cancel(const std::shared_ptr<Run>& run) {
  RunStatus previous{};
  {
    std::lock_guard lock(run->mutex_);
    previous = run->state_.status;
    if (is_final(previous)) return false;
    run->cancel_ = true;
    run->finish_locked(RunStatus::cancelled);
  }
  run->cancelled_.notify_all();
  if (previous == RunStatus::queued) {
    std::lock_guard lock(mutex_);
    queue_.erase(std::remove(queue_.begin(), queue_.end(), run), queue_.end());
  }
  spdlog::info("run {} cancelled (was {})", run->id(), to_string(previous));
  drop_old_runs();
  return true;
}

void RunManager::begin_stop() {
  std::vector<std::shared_ptr<Run>> runs;
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
    for (auto& [number, run] : runs_) runs.push_back(run);
  }
  queued_.notify_all();
  for (auto& run : runs) cancel(run);
}

void RunManager::stop() {
  begin_stop();
  for (auto& worker : workers_) {
    if (worker.joinable()) worker.join();
  }
}

void RunManager::work() {
  for (;;) {
    std::shared_ptr<Run> run;
    {
      std::unique_lock lock(mutex_);
      queued_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      run = queue_.front();
      queue_.pop_front();
    }
    execute(run);
  }
}

void RunManager::execute(const std::shared_ptr<Run>& run) {
  {
    std::lock_guard lock(run->mutex_);
    if (run->state_.status != RunStatus::queued) return;  // cancelled meanwhile
    run->state_.status = RunStatus::running;
    run->state_.started = std::chrono::system_clock::now();
    run->publish_status_locked();
  }
  spdlog::info("run {} running (waited {:.3f} s)", run->id(),
               seconds_between(run->state_.created, run->state_.started));

  // Progress goes out as a status event at every whole percent, not at every sample.
  auto report_progress = [&run](double progress) {
    progress = std::clamp(progress, 0.0, 1.0);
    run->state_.progress = progress;
    const int percent = static_cast<int>(std::floor(progress * 100.0));
    if (percent > run->reported_percent_) {
      run->reported_percent_ = percent;
      if (!is_final(run->state_.status)) run->publish_status_locked();
    }
  };

  // realtime_factor: sample k goes out no earlier than (t_k − t_first) / factor after the first.
  // The pacing happens here, in the run's worker, so it holds the worker slot meanwhile.
  const double factor = run->realtime_factor();
  bool first_sample = true;
  Clock::time_point wall_start;
  double t_first = 0;

  TuningObserver observer;
  observer.on_sample = [&](const Sample& sample, double progress) {
    if (factor > 0) {
      if (first_sample) {
        first_sample = false;
        wall_start = Clock::now();
        t_first = sample.t;
      } else {
        const auto due = wall_start + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>((sample.t - t_first) /
                                                                        factor));
        std::unique_lock lock(run->mutex_);
        run->cancelled_.wait_until(lock, due, [&] { return run->cancel_.load(); });
      }
    }
    const std::string data = io::sample_to_json(sample).dump();
    std::lock_guard lock(run->mutex_);
    run->publish_locked(EventType::sample, data);
    report_progress(progress);
  };
  observer.on_iteration = [&](const IterationRecord& record, double progress) {
    const std::string data =
        json{{"iteration", record.iteration}, {"best_mse", io::number_or_null(record.best_mse)}}
            .dump();
    std::lock_guard lock(run->mutex_);
    run->publish_locked(EventType::iteration, data);
    report_progress(progress);
  };

  const TuningMode mode = run->config().tuning.mode;
  observer.on_swarm = [&](const SwarmRecord& record) {
    const std::string data = io::swarm_record_to_json(record, mode).dump();
    std::lock_guard lock(run->mutex_);
    run->publish_locked(EventType::swarm, data);
  };

  TuningOptions options;
  options.threads = config_.tuning_threads;
  options.cancel = &run->cancel_;

  std::shared_ptr<TuningResult> result;
  std::string error;
  try {
    result = std::make_shared<TuningResult>(tune(run->config(), observer, options));
  } catch (const std::exception& e) {
    error = e.what();
  }

  RunSnapshot final_state;
  {
    std::lock_guard lock(run->mutex_);
    if (is_final(run->state_.status)) return;  // cancelled by a request; already published
    if (!result) {
      run->state_.error = error.empty() ? "unknown error" : error;
      run->finish_locked(RunStatus::failed);
    } else {
      run->state_.outcome = result->outcome;
      if (result->outcome == Outcome::cancelled) {
        run->finish_locked(RunStatus::cancelled);
      } else {
        run->state_.mse = result->mse;
        run->state_.weights = result->weights;
        run->state_.metrics = result->metrics;
        run->result_ = result;
        run->finish_locked(RunStatus::done);
      }
    }
    final_state = run->state_;
  }
  spdlog::info("run {} {} in {:.3f} s{}", run->id(), to_string(final_state.status),
               seconds_between(final_state.started, final_state.finished),
               final_state.status == RunStatus::failed
                   ? ": " + final_state.error
                   : (final_state.mse ? fmt::format(", mse {:.6g} ({})", *final_state.mse,
                                                    to_string(*final_state.outcome))
                                      : std::string()));
  drop_old_runs();
}

void RunManager::drop_old_runs() {
  std::vector<std::shared_ptr<Run>> dropped;  // released outside the lock
  {
    std::lock_guard lock(mutex_);
    std::vector<std::uint64_t> finished;  // oldest first
    for (auto& [number, run] : runs_) {
      std::lock_guard run_lock(run->mutex_);
      if (is_final(run->state_.status)) finished.push_back(number);
    }
    const auto keep = static_cast<std::size_t>(std::max(config_.max_finished_runs, 0));
    for (std::size_t i = 0; i + keep < finished.size(); ++i) {
      dropped.push_back(runs_.at(finished[i]));
      runs_.erase(finished[i]);
    }
  }
  for (auto& run : dropped) spdlog::info("run {} dropped (finished runs are capped at {})",
                                         run->id(), config_.max_finished_runs);
}

}  // namespace cdnc::server
