// Executing one run on a worker (run_manager.hpp): its state (start, finish), its observers (the
// events and the progress they publish), its pacing, and how the core's outcome or error becomes
// its final status.
#include "jobs/run_manager.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "cdnc/io/json.hpp"

namespace cdnc::server {

namespace {

using Clock = std::chrono::steady_clock;
using io::json;

double seconds_between(std::chrono::system_clock::time_point from,
                       std::chrono::system_clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

//! realtime_factor: sample k goes out no earlier than (t_k − t_first) / factor after the first.
//! The pacing happens in the run's own thread (a paced slot, RunManager::work), not a worker.
class Pacer {
 public:
  explicit Pacer(double factor) : factor_(factor) {}
  //! When the sample at time t is due; nullopt if it goes out at once.
  std::optional<Clock::time_point> due(double t) {
    if (factor_ <= 0) return std::nullopt;
    if (first_) {
      first_ = false;
      wall_start_ = Clock::now();
      t_first_ = t;
      return std::nullopt;
    }
    return wall_start_ + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double>((t - t_first_) / factor_));
  }

 private:
  const double factor_;
  bool first_ = true;
  Clock::time_point wall_start_;
  double t_first_ = 0;
};

}  // namespace

bool Run::start() {
  std::chrono::system_clock::time_point created, started;
  {
    std::lock_guard lock(mutex_);
    if (state_.status != JobStatus::queued) return false;  // cancelled meanwhile
    state_.status = JobStatus::running;
    created = state_.created;
    started = state_.started = std::chrono::system_clock::now();
    publish_status_locked();
  }
  changed();
  spdlog::info("run {} running (waited {:.3f} s)", id(), seconds_between(created, started));
  return true;
}

void Run::report_progress_locked(double progress) {
  progress = std::clamp(progress, 0.0, 1.0);
  state_.progress = progress;
  const int percent = static_cast<int>(std::floor(progress * 100.0));
  if (percent > reported_percent_) {
    reported_percent_ = percent;
    if (!is_final(state_.status)) publish_status_locked();
  }
}

TuningObserver Run::observer() {
  // The callbacks hold the run: they may outlive this call (the core keeps them while it runs).
  auto run = std::static_pointer_cast<Run>(shared_from_this());
  auto pacer = std::make_shared<Pacer>(realtime_factor());
  // The events' data are written into one buffer, formatted as the JSON views would write
  // them but without building a JSON tree (see io::append_sample_json). The observer's calls
  // come from the run's worker, one at a time.
  auto data = std::make_shared<std::string>();

  TuningObserver observer;
  observer.on_sample = [run, pacer, data,
                        columns = plant_columns(config())](const Sample& sample, double progress) {
    if (const auto due = pacer->due(sample.t)) {
      std::unique_lock lock(run->mutex_);
      run->cancelled_.wait_until(lock, *due, [&] { return run->cancel_.load(); });
    }
    data->clear();
    io::append_sample_json(*data, sample, columns);
    {
      std::lock_guard lock(run->mutex_);
      run->publish_locked(EventType::sample, *data);
      run->report_progress_locked(progress);
    }
    run->changed();
  };
  observer.on_iteration = [run, data](const IterationRecord& record, double progress) {
    *data =
        json{{"iteration", record.iteration}, {"best_mse", io::number_or_null(record.best_mse)}}
            .dump();
    {
      std::lock_guard lock(run->mutex_);
      run->publish_locked(EventType::iteration, *data);
      run->report_progress_locked(progress);
    }
    run->changed();
  };
  observer.on_warnings = [run](const std::vector<Warning>& warnings) {
    std::lock_guard lock(run->mutex_);
    run->state_.warnings = warnings;
  };
  observer.on_swarm = [run, data, mode = config().tuning.mode](const SwarmRecord& record) {
    data->clear();
    io::append_swarm_record_json(*data, record, mode);
    std::lock_guard lock(run->mutex_);
    run->publish_locked(EventType::swarm, *data);
  };
  // kind mpc: each sample's plan, with its solve time (not in the stored result: it is the
  // one figure of a run that is not deterministic).
  observer.on_plan = [run, data](const MpcPlan& plan, double seconds) {
    json doc = io::plan_to_json(plan);
    doc["solve_seconds"] = seconds;
    *data = doc.dump();
    run->figures_->observe_solve(seconds);
    std::lock_guard lock(run->mutex_);
    run->publish_locked(EventType::plan, *data);
  };
  observer.on_prediction = [run, data](double t, const PlanPoint* path, int count) {
    *data = json{{"t", t}, {"path", io::path_to_json({path, path + count})}}.dump();
    std::lock_guard lock(run->mutex_);
    run->publish_locked(EventType::prediction, *data);
  };
  return observer;
}

void Run::finish(std::shared_ptr<TuningResult> result, const std::string& error) {
  RunSnapshot final_state;
  {
    std::lock_guard lock(mutex_);
    if (is_final(state_.status)) return;  // cancelled by a request; already published
    if (!result) {
      // Could not run: the core threw (bad input it found late, or a bug). What happened to a
      // run that ran (cancelled by the core, diverged) is in its outcome instead.
      state_.error = error.empty() ? "unknown error" : error;
      finish_locked(JobStatus::failed);
    } else {
      state_.outcome = result->outcome;
      if (result->outcome == Outcome::cancelled) {
        finish_locked(JobStatus::cancelled);
      } else {
        state_.mse = result->mse;
        state_.weights = result->weights;
        state_.metrics = result->metrics;
        result_ = result;
        finish_locked(JobStatus::done);
      }
    }
    final_state = state_;
  }
  changed();
  spdlog::info("run {} {} in {:.3f} s{}", id(), to_string(final_state.status),
               seconds_between(final_state.started, final_state.finished),
               final_state.status == JobStatus::failed
                   ? ": " + final_state.error
                   : (final_state.mse ? fmt::format(", mse {:.6g} ({})", *final_state.mse,
                                                    to_string(*final_state.outcome))
                                      : std::string()));
}

void Run::execute(TaskPool& pool) {
  if (!start()) return;
  const TuningObserver callbacks = observer();
  TuningOptions options;
  options.pool = &pool;
  options.cancel = &cancel_;
  std::shared_ptr<TuningResult> result;
  std::string error;
  try {
    // A group is a comparison: its mpc entry runs untuned when the comparison is online.
    result = std::make_shared<TuningResult>(group() ? run_comparison_entry(config(), callbacks, options)
                                                    : tune(config(), callbacks, options));
    figures_->substeps += result->substeps;
  } catch (const std::exception& e) {
    error = e.what();
  }
  finish(std::move(result), error);
}

}  // namespace cdnc::server
