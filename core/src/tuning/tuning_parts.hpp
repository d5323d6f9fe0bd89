#pragma once
// What tuning.cpp's two kinds of search share: the swarm's (tuning.cpp) and pagmo's
// (pagmo_tuning.cpp): threads and pools, the scoring of a swarm by the batch kernels, the swarm's
// record, the tuned run of an offline search, the best's predicted path. Private to the tuning room.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <thread>

#include "cdnc/controllers/mpc.hpp"
#include "cdnc/plant/prediction.hpp"
#include "cdnc/kernels/simd.hpp"
#include "cdnc/tuning/swarm.hpp"
#include "cdnc/tuning/task_pool.hpp"
#include "kernels/horizon_batch.hpp"
#include "plant/plant_loop.hpp"
#include "tuning/pagmo_search.hpp"
#include "tuning/sample_search.hpp"

namespace cdnc::detail::tuning_parts {

constexpr double kInf = std::numeric_limits<double>::infinity();

//! RK4 substeps of a real-plant run: it advances after every row but a completed run's last.
inline std::uint64_t real_plant_substeps(const Config&, const SimulationResult& run) {
  return static_cast<std::uint64_t>(run.plant_steps);
}

//! A candidate's values as a controller's parameters.
inline Weights weights_of(const std::vector<double>& values) {
  Weights w(static_cast<int>(values.size()));
  for (int d = 0; d < w.size(); ++d) w[d] = values[static_cast<std::size_t>(d)];
  return w;
}

//! `count` values from `values` as a controller's parameters.
inline Weights weights_of(const double* values, int count) {
  Weights w(count);
  for (int d = 0; d < count; ++d) w[d] = values[d];
  return w;
}

//! Adds the wall time of its life to `seconds` (the kernels' share of a run, TuningResult).
class KernelClock {
 public:
  explicit KernelClock(double& seconds) : seconds_(seconds), start_(std::chrono::steady_clock::now()) {}
  ~KernelClock() { seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
  KernelClock(const KernelClock&) = delete;
  KernelClock& operator=(const KernelClock&) = delete;

 private:
  double& seconds_;
  std::chrono::steady_clock::time_point start_;
};

inline bool cancelled(const TuningOptions& options) {
  return options.cancel != nullptr && options.cancel->load(std::memory_order_relaxed);
}

//! The threads asked for (0 means one per hardware thread), at most `useful`.
inline int thread_count(const TuningOptions& options, int useful) {
  int threads = options.threads > 0 ? options.threads
                                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::clamp(threads, 1, std::max(1, useful));
}

//! Substeps an online PSO iteration must integrate (particles × horizon × substeps) for each
//! thread beyond the first. The threads meet at the end of every iteration, and a hand-off
//! costs tens of microseconds when the two cores are not both running this process (a busy
//! machine, a VM's vCPUs): the default search (20 × 20 × 10 = 4,000 substeps, a few µs an
//! iteration) ran 1.04× faster on two threads for 1.9× the CPU, an offline iteration (1.2
//! million substeps) 1.5× faster. From 250,000 (a quarter of a millisecond) the hand-offs
//! cost a few per cent. docs/benchmarks.md has the figures.
constexpr double kOnlineSubstepsPerExtraThread = 250000;

//! Threads an online sample's search uses, at most `available`: one, and another for each
//! kOnlineSubstepsPerExtraThread an iteration integrates. A result never depends on it.
inline int online_threads(const Config& config, int available) {
  const double per_iteration = static_cast<double>(config.pso.particles) * config.tuning.horizon * config.substeps;
  const double pays = 1 + std::floor(per_iteration / kOnlineSubstepsPerExtraThread);
  return static_cast<int>(std::clamp(pays, 1.0, static_cast<double>(std::max(1, available))));
}

//! The shared pool of the options (leased for the run), or one of this run's own.
struct PoolChoice {
  PoolChoice(const TuningOptions& options, int useful) {
    if (options.pool == nullptr) {
      own.emplace(thread_count(options, useful));
    } else {
      lease.emplace(*options.pool);
    }
  }
  TaskPool& get(const TuningOptions& options) { return own ? *own : *options.pool; }
  std::optional<TaskPool> own;
  std::optional<TaskPool::Lease> lease;
};

//! One offline PSO iteration. The draws and the moves run on this thread (a few hundred
//! operations). Then score() fills fitness[p] for every particle's new position, with the
//! particle's personal best as its bound, and each particle is offered its score in order.
template <class Score>
void iterate(Swarm& swarm, const PsoParams& pso, Random& random, std::vector<double>& draws,
             std::vector<double>& fitness, Score&& score) {
  draw_move(swarm.size(), swarm.dimensions(), random, draws);
  move_swarm(swarm, pso, draws);
  fitness.resize(static_cast<std::size_t>(swarm.size()));
  score();
  update_bests(swarm, fitness);  // score() made NaN comparable
}

//! The fitness of the particles in the columns of `weights` by a batch kernel,
//! evaluate(batch, advances). `bounds` is null or holds one bound per particle. Each thread
//! runs one stream of lanes, and a lane claims the next particle as soon as it frees up. A particle's fitness depends only on its weights and bound, never on
//! which lane or thread scored it. `advances` needs a slot for each of the pool's threads.
template <class Evaluate>
void score(TaskPool& pool, SimdPath simd, const Swarm::Matrix& weights, const double* bounds,
           std::vector<double>& fitness, std::vector<std::uint64_t>& advances, Evaluate&& evaluate) {
  const int particles = static_cast<int>(weights.cols());
  fitness.resize(static_cast<std::size_t>(particles));
  std::atomic<int> next{0};
  const detail::HorizonBatch batch{weights.data(), static_cast<int>(weights.rows()), bounds,
                                   fitness.data(), particles, &next};
  const int lanes = simd_lanes(simd);
  const int streams = std::min({pool.threads(), (particles + lanes - 1) / lanes,
                                static_cast<int>(advances.size())});
  pool.run(streams, [&](int stream) { evaluate(batch, advances[stream]); });
  for (double& f : fitness) f = detail::comparable(f);
}

//! The swarm's record for the observer and the result; `result.swarm` was reserved, so this
//! allocates nothing.
inline void record_swarm(TuningResult& result, const TuningObserver& observer, const Swarm& swarm,
                  const PsoParams& pso, int iteration, double t) {
  const SwarmSpread spread = swarm_spread(swarm, pso);
  result.swarm.push_back({iteration, t, spread.best, spread.mean, spread.worst, spread.diversity,
                          swarm.global_best()});
  if (observer.on_swarm) observer.on_swarm(result.swarm.back());
}

//! The tuned run's rows, columns, MSE, outcome and scorecard into `result`, in one place.
inline void adopt_run(TuningResult& result, SimulationResult&& run) {
  result.samples = std::move(run.samples);
  result.columns = run.columns;
  result.mse = run.mse;
  result.outcome = run.outcome;
  result.metrics = run.metrics;
}

//! The real-plant run of an offline search's result.weights, into `result` (rows, MSE,
//! outcome, scorecard, substeps); progress runs from steps / episodes to 1.
inline void run_tuned_offline(const Config& config, const RunGrid& grid, const TuningObserver& observer,
                       const TuningOptions& options, int steps, double episodes, TuningResult& result) {
  const int samples = grid.samples;
  ControllerMemory memory;
  SimulationResult run = detail::run_real_plant(
      config, options.plant_robot ? *options.plant_robot : real_robot(config), grid, samples,
      [&](int k, const RobotState& state, const TrackingError& error) -> std::optional<Torques> {
        if (cancelled(options)) return std::nullopt;
        return requested_torques(config, result.weights, control_input(grid.reference, k, state, error),
                                 memory);
      },
      [&, taken = 0](const Sample& row) mutable {
        ++taken;
        if (observer.on_sample) {
          observer.on_sample(row, (steps + static_cast<double>(taken) / samples) / episodes);
        }
      });
  result.substeps += real_plant_substeps(config, run);
  adopt_run(result, std::move(run));
}

//! What the global best expects at sample k: the positions at k+1 … k+H of the horizon its
//! fitness was scored on (the disturbance-free model, the controller's memory carried along),
//! predicted once more by the scalar model for the record. The search's kernels score every
//! particle but keep no paths; this one prediction a sample costs 1/(particles · iterations)
//! of the search.
//! Appends the H positions to `path` (reserved by the caller: no allocation).
void predict_path(const Config& config, const PredictionModel& model, const Reference& ref, int k,
                  const RobotState& start, const Weights& weights, ControllerMemory memory,
                  std::vector<PlanPoint>& path);

//! The end of an on-line sample once the search has its best: `best` becomes the run's weights,
//! its predicted path is recorded and announced (on_prediction), and its torques are requested.
inline Torques act_on_best(const Config& config, const PredictionModel& model, const Reference& ref, int k,
                           const RobotState& state, const TrackingError& error, const Weights& best,
                           ControllerMemory& memory, TuningResult& result, const TuningObserver& observer) {
  result.weights = best;
  const std::size_t first = result.predictions.size();
  predict_path(config, model, ref, k, state, best, memory, result.predictions);
  if (observer.on_prediction) {
    observer.on_prediction(k * config.sample_time, result.predictions.data() + first, config.tuning.horizon);
  }
  return requested_torques(config, best, control_input(ref, k, state, error), memory);
}

//! The closed-loop MPC run of `weights` as a TuningResult: rows, plans (each reported to
//! on_plan, then its row to on_sample with progress from `progress_start` to 1) and scorecard.
//! Cancelling keeps the rows so far (tuning.cpp).
TuningResult run_mpc(const Config& config, const Weights& weights, const TuningObserver& observer,
                     const TuningOptions& options, double progress_start);

//! One offline MPC episode of `weights` on `model` (with_model_plant(config)): the
//! cost_weights-weighted mean of the cost terms over `grid`'s samples, +∞ once past `bound`
//! (whose total it stops at) or diverged; adds its RK4 substeps to `substeps` (tuning.cpp).
double mpc_episode(const Config& config, const Config& model, const RunGrid& grid, const Weights& weights,
                   double bound, const TuningOptions& options, std::uint64_t& substeps);

//! pagmo's optimisers (tuning.optimizer cmaes, xnes, sade): pagmo_tuning.cpp.
TuningResult tune_offline_pagmo(const Config& config, const TuningObserver& observer, const TuningOptions& options);
TuningResult tune_online_pagmo(const Config& config, const TuningObserver& observer, const TuningOptions& options);

}  // namespace cdnc::detail::tuning_parts
