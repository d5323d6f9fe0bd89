#include "cdnc/tuning/tuning.hpp"

#include "tuning/tuning_parts.hpp"

namespace cdnc {
namespace detail::tuning_parts {

//! What the global best expects at sample k: the positions at k+1 … k+H of the horizon its
//! fitness was scored on (the disturbance-free model, the controller's memory carried along),
//! predicted once more by the scalar model for the record. The search's kernels score every
//! particle but keep no paths; this one prediction a sample costs 1/(particles · iterations)
//! of the search.
//! Appends the H positions to `path` (reserved by the caller: no allocation).
void predict_path(const Config& config, const PredictionModel& model, const Reference& ref, int k,
                  const RobotState& start, const Weights& weights, ControllerMemory memory,
                  std::vector<PlanPoint>& path) {
  const int horizon = config.tuning.horizon;
  RobotState state = start;
  Heading heading = Heading::of(state.theta);
  for (int j = 0; j < horizon; ++j) {
    const TrackingError error = tracking_error(ref, k + j, state, heading.cos, heading.sin);
    const Torques tau = control(config, weights, control_input(ref, k + j, state, error), memory);
    model.advance(state, heading, tau);
    path.push_back({state.x, state.y});
  }
}

}  // namespace detail::tuning_parts

namespace {

using namespace detail::tuning_parts;

TuningResult tune_offline(const Config& config, const TuningObserver& observer,
                          const TuningOptions& options) {
  const RunGrid grid = make_run_grid(config);
  const Config model = with_model_plant(config);  // what the episodes drive (PLANT.md)
  const PsoParams& pso = config.pso;
  PoolChoice choice(options, pso.particles);
  TaskPool& pool = choice.get(options);
  Random random(pso.seed);
  Swarm swarm = make_swarm(pso, random);
  std::vector<double> fitness, draws;
  const double episodes = pso.iterations + 1.0;  // the initial swarm, then each iteration

  TuningResult result;
  result.warnings = grid.warnings;
  if (observer.on_warnings) observer.on_warnings(grid.warnings);
  result.iterations.reserve(static_cast<std::size_t>(pso.iterations));
  result.swarm.reserve(static_cast<std::size_t>(pso.iterations));
  const SimdPath simd = supported_simd(options.simd);
  const detail::EpisodeProblem problem{&config, &grid};
  auto run_episodes = [&](const detail::HorizonBatch& batch, std::uint64_t& advanced) {
    detail::evaluate_episodes(simd, problem, batch, advanced);
  };
  double kernel_seconds = 0;
  // The samples the episodes advanced, in one slot per thread so that no two threads share one.
  std::vector<std::uint64_t> advances(static_cast<std::size_t>(pool.threads()), 0);
  {
    KernelClock clock(kernel_seconds);
    score(pool, simd, swarm.position, nullptr, fitness, advances, run_episodes);
  }
  update_bests(swarm, fitness);
  result.evaluations = static_cast<std::uint64_t>(pso.particles);
  // The reported best MSE is eq. 21 unweighted, whatever cost_weights shape the fitness. The
  // plant and laws are the kernel's arithmetic (plant_lanes.hpp), so with cost_weights all 1
  // it is the swarm's best fitness bit for bit, and never rises.
  std::optional<Weights> scored;  // the weights best_mse belongs to
  double best_mse = kInf;
  for (int iteration = 1; iteration <= pso.iterations; ++iteration) {
    if (cancelled(options)) {
      result.outcome = Outcome::cancelled;
      break;
    }
    iterate(swarm, pso, random, draws, fitness, [&] {
      KernelClock clock(kernel_seconds);
      score(pool, simd, swarm.position, swarm.best_fitness.data(), fitness, advances, run_episodes);
    });
    if (scored != swarm.global_best()) {
      scored = swarm.global_best();
      const SimulationResult run = simulate(model, grid, *scored);  // the tuner's view: the model
      result.substeps += real_plant_substeps(config, run);
      best_mse = run.outcome == Outcome::completed ? run.mse : kInf;
    }
    result.evaluations = static_cast<std::uint64_t>(pso.particles) * (static_cast<std::uint64_t>(iteration) + 1);
    const IterationRecord record{iteration, best_mse, result.evaluations};
    result.iterations.push_back(record);
    if (observer.on_iteration) observer.on_iteration(record, iteration / episodes);
    record_swarm(result, observer, swarm, pso, iteration, 0.0);
  }

  result.weights = swarm.global_best();
  result.kernel_seconds = kernel_seconds;
  for (std::uint64_t a : advances) result.substeps += a * static_cast<std::uint64_t>(config.substeps);
  if (result.outcome == Outcome::cancelled) return result;
  run_tuned_offline(config, grid, observer, options, pso.iterations, episodes, result);
  return result;
}

}  // namespace

namespace detail::tuning_parts {

//! The closed-loop MPC run of `weights` as a TuningResult: rows, plans (each reported to
//! on_plan, then its row to on_sample with progress from `progress_start` to 1) and scorecard.
//! Cancelling keeps the rows so far.
TuningResult run_mpc(const Config& config, const Weights& weights, const TuningObserver& observer,
                     const TuningOptions& options, double progress_start) {
  const int samples = sample_count(config);
  // The warnings go out before the first sample, as for the other kinds; the run's own grid
  // is built inside simulate_mpc, so the observer's copy comes from a grid of its own.
  if (observer.on_warnings) observer.on_warnings(make_run_grid(config).warnings);
  MpcRunHooks hooks;
  hooks.cancel = options.cancel;
  int taken = 0;
  hooks.on_sample = [&](const Sample& row, const MpcPlan& plan, double seconds) {
    ++taken;
    if (observer.on_plan) observer.on_plan(plan, seconds);
    if (observer.on_sample) {
      observer.on_sample(row, progress_start + (1 - progress_start) * taken / samples);
    }
  };
  MpcRunResult mpc = simulate_mpc(config, mpc_params(weights, config.controller.mpc),
                                  options.plant_robot ? *options.plant_robot : real_robot(config), hooks);
  TuningResult result;
  result.weights = weights;
  result.substeps = real_plant_substeps(config, mpc.run) +
                    mpc.predicted_samples * static_cast<std::uint64_t>(config.substeps);
  adopt_run(result, std::move(mpc.run));
  result.plans = std::move(mpc.plans);
  result.warnings = std::move(mpc.run.warnings);
  return result;
}

//! One episode: MPC with these weights on the model (the nominal robot, with the disturbance);
//! the run stops once its weighted cost reaches the bound (a particle's personal best, so it
//! cannot improve on it). Its fitness: the cost_weights-weighted mean of the cost terms, +∞
//! once past the bound or diverged.
double mpc_episode(const Config& config, const Config& model, const RunGrid& grid, const Weights& weights,
                   double bound, const TuningOptions& options, std::uint64_t& substeps) {
  const auto& cost_weights = config.tuning.cost_weights;
  const double total_bound = bound * grid.samples;
  double total = 0;
  std::atomic<bool> stop{false};
  MpcRunHooks hooks;
  hooks.cancel = &stop;
  int k = 0;
  hooks.on_sample = [&](const Sample& row, const MpcPlan&, double) {
    const TrackingError error{row.e_x, row.e_y, row.e_theta};
    const auto terms = cost_terms(grid.reference, k++, error, {row.wheel_right, row.wheel_left});
    for (int i = 0; i < kCostTerms; ++i) total += cost_weights[i] * terms[i];
    if (total >= total_bound || cancelled(options)) stop.store(true, std::memory_order_relaxed);
  };
  const MpcRunResult run = simulate_mpc(model, mpc_params(weights, config.controller.mpc), config.robot, hooks);
  substeps += real_plant_substeps(config, run.run) + run.predicted_samples * static_cast<std::uint64_t>(config.substeps);
  if (run.run.outcome != Outcome::completed || total >= total_bound) return kInf;
  return total / grid.samples;
}

}  // namespace detail::tuning_parts

namespace {

//! Offline tuning for the kinds the batch kernels cannot run (mpc): PSO as tune_offline does
//! it, each particle's fitness one scalar MPC episode (the cost_weights-weighted mean of the
//! cost terms, +∞ once past the particle's personal best or diverged), the particles spread
//! over the pool. A fitness depends only on its particle's weights and bound, so the result is
//! the same for any thread count.
TuningResult tune_offline_scalar(const Config& config, const TuningObserver& observer,
                                 const TuningOptions& options) {
  const RunGrid grid = make_run_grid(config);  // the reference of the cost terms
  const Config model = with_model_plant(config);  // what the episodes drive (PLANT.md)
  const PsoParams& pso = config.pso;
  PoolChoice choice(options, pso.particles);
  TaskPool& pool = choice.get(options);
  Random random(pso.seed);
  Swarm swarm = make_swarm(pso, random);
  std::vector<double> fitness, draws;
  const double episodes = pso.iterations + 1.0;
  std::vector<std::uint64_t> work(static_cast<std::size_t>(pool.threads()), 0);  // one slot per thread

  auto episode = [&](const Weights& weights, double bound, std::uint64_t& substeps) {
    return mpc_episode(config, model, grid, weights, bound, options, substeps);
  };
  auto score_all = [&](const double* bounds) {
    const int particles = swarm.size();
    fitness.resize(static_cast<std::size_t>(particles));
    std::atomic<int> next{0};
    const int streams = std::min(pool.threads(), particles);
    pool.run(streams, [&](int stream) {
      for (int p = next++; p < particles; p = next++) {
        const double bound = bounds != nullptr ? bounds[p] : kInf;
        fitness[p] = detail::comparable(episode(Swarm::weights_of(swarm.position, p), bound, work[stream]));
      }
    });
  };

  TuningResult result;
  result.iterations.reserve(static_cast<std::size_t>(pso.iterations));
  result.swarm.reserve(static_cast<std::size_t>(pso.iterations));
  score_all(nullptr);
  update_bests(swarm, fitness);
  result.evaluations = static_cast<std::uint64_t>(pso.particles);
  std::optional<Weights> scored;  // the weights best_mse belongs to
  double best_mse = kInf;
  std::uint64_t substeps = 0;
  for (int iteration = 1; iteration <= pso.iterations; ++iteration) {
    if (cancelled(options)) {
      result.outcome = Outcome::cancelled;
      break;
    }
    iterate(swarm, pso, random, draws, fitness, [&] { score_all(swarm.best_fitness.data()); });
    if (scored != swarm.global_best()) {
      scored = swarm.global_best();
      // The reported best MSE is eq. 21 unweighted, whatever cost_weights shape the fitness.
      const SimulationResult run = simulate(model, grid, *scored);  // the tuner's view: the model
      substeps += real_plant_substeps(config, run);
      best_mse = run.outcome == Outcome::completed ? run.mse : kInf;
    }
    result.evaluations = static_cast<std::uint64_t>(pso.particles) * (static_cast<std::uint64_t>(iteration) + 1);
    const IterationRecord record{iteration, best_mse, result.evaluations};
    result.iterations.push_back(record);
    if (observer.on_iteration) observer.on_iteration(record, iteration / episodes);
    record_swarm(result, observer, swarm, pso, iteration, 0.0);
  }
  for (std::uint64_t w : work) substeps += w;
  if (result.outcome == Outcome::cancelled) {
    result.weights = swarm.global_best();
    result.substeps = substeps;
    return result;
  }
  TuningResult run = run_mpc(config, swarm.global_best(), observer, options, pso.iterations / episodes);
  run.evaluations = result.evaluations;
  run.iterations = std::move(result.iterations);
  run.swarm = std::move(result.swarm);
  run.substeps += substeps;
  return run;
}

TuningResult tune_online(const Config& config, const TuningObserver& observer,
                         const TuningOptions& options) {
  const int horizon = config.tuning.horizon;
  const RunGrid grid = make_run_grid(config, horizon);
  const Reference& ref = grid.reference;
  const PsoParams& pso = config.pso;
  const int samples = grid.samples;
  const PredictionModel model(config.robot, config.sample_time, config.substeps);
  // No more threads than the iterations' work pays for (a pool of its own has no idle ones).
  const int useful = online_threads(config, pso.particles);
  PoolChoice choice(options, useful);
  TaskPool& pool = choice.get(options);
  Random random(pso.seed);
  Swarm swarm = make_swarm(pso, random);
  detail::SampleSearch search(swarm, pso, random);
  const detail::HorizonShaping shaped = detail::HorizonShaping::of(config.tuning);
  const SimdPath simd = supported_simd(options.simd);
  // One slot per thread of the search (their count caps the threads).
  std::vector<std::uint64_t> advances(static_cast<std::size_t>(std::min(useful, pool.threads())), 0);

  TuningResult result;
  result.warnings = grid.warnings;
  if (observer.on_warnings) observer.on_warnings(grid.warnings);
  result.iterations.reserve(static_cast<std::size_t>(samples));
  result.swarm.reserve(static_cast<std::size_t>(samples));
  result.prediction_horizon = horizon;
  result.predictions.reserve(static_cast<std::size_t>(samples) * horizon);
  ControllerMemory memory;  // of the real run
  SimulationResult run = detail::run_real_plant(
      config, options.plant_robot ? *options.plant_robot : real_robot(config), grid, samples,
      [&](int k, const RobotState& state, const TrackingError& error) -> std::optional<Torques> {
        detail::HorizonProblem problem{&config, &model, &ref, k, state, Heading::of(state.theta),
                                       error, memory, shaped};
        // The state has moved since the last sample: every personal best is scored afresh
        // (at k = 0 the personal bests are the initial positions), then the swarm moves. Every
        // pso.iterations moves (so once a sample, and every round of the warm-up) the search
        // starts afresh around the best found; the initial swarm is already fresh.
        const detail::SearchRounds rounds{k == 0 ? config.tuning.warmup_iterations : pso.iterations,
                                          config.tuning.rescatter ? pso.iterations : 0, k > 0};
        if (!search.run(pool, simd, problem, rounds, options.cancel, advances)) return std::nullopt;
        // Every personal best rescored, then each iteration's particles.
        result.evaluations += static_cast<std::uint64_t>(pso.particles) * (static_cast<std::uint64_t>(rounds.iterations) + 1);
        const Weights best = swarm.global_best();
        // Reported as eq. 21's plain mean over the horizon, whatever shapes the fitness: the
        // kernels add up the plain costs alongside (the best's prediction ran to its end).
        const double best_mse = shaped.is_plain() ? swarm.global_best_fitness()
                                                  : search.global_best_plain_total() / horizon;
        result.iterations.push_back({k + 1, best_mse, result.evaluations});
        record_swarm(result, observer, swarm, pso, k + 1, k * config.sample_time);
        return act_on_best(config, model, ref, k, state, error, best, memory, result, observer);
      },
      [&](const Sample& row) {
        if (observer.on_sample) {
          observer.on_sample(row, static_cast<double>(result.iterations.size()) / samples);
        }
      });
  for (std::uint64_t a : advances) result.substeps += a * static_cast<std::uint64_t>(config.substeps);
  result.substeps += real_plant_substeps(config, run);
  result.substeps += static_cast<std::uint64_t>(result.predictions.size()) * config.substeps;
  adopt_run(result, std::move(run));
  return result;
}


}  // namespace

TuningResult tune(const Config& config, const TuningObserver& observer, const TuningOptions& options) {
  validate_for_tuning(config);
  TuningResult result;
  if (config.tuning.optimizer != OptimizerKind::pso) {
    result = config.tuning.mode == TuningMode::online ? tune_online_pagmo(config, observer, options)
                                                      : tune_offline_pagmo(config, observer, options);
  } else if (config.tuning.evaluations > 0) {
    // The budget as PSO iterations: whole iterations of the swarm (validation keeps one at least).
    Config budgeted = config;
    budgeted.pso.iterations = static_cast<int>(config.tuning.evaluations / config.pso.particles);
    budgeted.tuning.evaluations = 0;
    result = tune(budgeted, observer, options);
  } else {
    result = config.tuning.mode == TuningMode::online ? tune_online(config, observer, options)
             : config.controller.kind == ControllerKind::mpc
                 ? tune_offline_scalar(config, observer, options)
                 : tune_offline(config, observer, options);
  }
  result.kind = config.controller.kind;
  result.mode = config.tuning.mode;
  result.optimizer = config.tuning.optimizer;
  return result;
}

TuningResult run_comparison_entry(const Config& config, const TuningObserver& observer,
                                  const TuningOptions& options) {
  if (config.controller.kind != ControllerKind::mpc || config.tuning.mode != TuningMode::online) {
    return tune(config, observer, options);
  }
  validate_for_comparison(config);
  TuningResult result = run_mpc(config, *controller_info(ControllerKind::mpc).defaults, observer, options, 0);
  result.kind = config.controller.kind;
  result.mode = config.tuning.mode;
  return result;
}

}  // namespace cdnc
