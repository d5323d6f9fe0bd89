#include "tuning/tuning_parts.hpp"

namespace cdnc::detail::tuning_parts {

// pagmo's optimisers (tuning.optimizer cmaes, xnes, sade): the same runs as the swarm's, the
// search being detail::PagmoSearch, whose every fitness the batch kernels compute.

//! The population's record for the observer and the result, as record_swarm.
void record_population(TuningResult& result, const TuningObserver& observer, const detail::PagmoSearch& search,
                       int iteration, double t) {
  const detail::PopulationSpread spread = search.spread();
  result.swarm.push_back({iteration, t, spread.best, spread.mean, spread.worst, spread.diversity,
                          weights_of(search.incumbent())});
  if (observer.on_swarm) observer.on_swarm(result.swarm.back());
}

//! Streams that score `count` candidates: no more than the pool, the lanes' share or the slots.
int candidate_streams(const TaskPool& pool, SimdPath simd, int count, std::size_t slots) {
  const int lanes = simd_lanes(simd);
  return std::max(1, std::min({pool.threads(), (count + lanes - 1) / lanes, static_cast<int>(slots)}));
}

//! What a search cost, into its result: evaluations, kernel and pagmo time, the substeps of the
//! episodes each stream advanced.
void count_search(TuningResult& result, const detail::PagmoSearch& search, double kernel_seconds,
                  const std::vector<std::uint64_t>& advances, const Config& config) {
  result.evaluations = search.evaluations();
  result.lone_evaluations = search.misses();
  result.kernel_seconds = kernel_seconds;
  result.generation_seconds = search.generation_seconds();
  result.recording_seconds = search.recording_seconds();
  for (std::uint64_t a : advances) result.substeps += a * static_cast<std::uint64_t>(config.substeps);
}

TuningResult tune_offline_pagmo(const Config& config, const TuningObserver& observer, const TuningOptions& options) {
  const RunGrid grid = make_run_grid(config);
  const int population = population_size(config);
  PoolChoice choice(options, population);
  TaskPool& pool = choice.get(options);
  const SimdPath simd = supported_simd(options.simd);
  const detail::EpisodeProblem problem{&config, &grid};
  const int dimensions = config.pso.lower.size();
  std::vector<std::uint64_t> advances(static_cast<std::size_t>(pool.threads()), 0);
  double kernel_seconds = 0;
  const detail::BatchFitness episodes_kernel = [&](const double* xs, int count, double* fitness, double* plain) {
    KernelClock clock(kernel_seconds);
    std::atomic<int> next{0};
    const detail::HorizonBatch batch{xs, dimensions, nullptr, fitness, count, &next};
    pool.run(candidate_streams(pool, simd, count, advances.size()),
             [&](int stream) { detail::evaluate_episodes(simd, problem, batch, advances[stream]); });
    for (int i = 0; i < count; ++i) {
      fitness[i] = detail::comparable(fitness[i]);
      if (plain != nullptr) plain[i] = fitness[i];
    }
  };
  // Kind mpc: the batch kernels do not run it; a candidate's fitness is one scalar MPC episode
  // (as PSO's tune_offline_scalar scores a particle, with no personal best to stop at), the
  // batch's candidates spread over the pool. RK4 substeps are counted in `mpc_substeps`.
  const bool mpc = config.controller.kind == ControllerKind::mpc;
  const Config model = with_model_plant(config);
  std::vector<std::uint64_t> mpc_substeps(static_cast<std::size_t>(pool.threads()), 0);
  const detail::BatchFitness mpc_episodes = [&](const double* xs, int count, double* fitness, double* plain) {
    KernelClock clock(kernel_seconds);
    std::atomic<int> next{0};
    pool.run(std::max(1, std::min(pool.threads(), count)), [&](int stream) {
      for (int i = next++; i < count; i = next++) {
        const Weights w = weights_of(xs + static_cast<std::ptrdiff_t>(i) * dimensions, dimensions);
        fitness[i] = detail::comparable(mpc_episode(config, model, grid, w, kInf, options, mpc_substeps[stream]));
        if (plain != nullptr) plain[i] = fitness[i];
      }
    });
  };
  const detail::BatchFitness& evaluate = mpc ? mpc_episodes : episodes_kernel;
  const long long budget = tuning_budget(config);
  const int generations = static_cast<int>(budget / population);
  const double episodes = generations + 1.0;

  TuningResult result;
  if (!mpc) {  // run_mpc reports MPC's warnings, before its first sample
    result.warnings = grid.warnings;
    if (observer.on_warnings) observer.on_warnings(grid.warnings);
  }
  result.iterations.reserve(static_cast<std::size_t>(generations));
  result.swarm.reserve(static_cast<std::size_t>(generations));
  detail::PagmoSearch search(config);
  search.start(evaluate);
  std::optional<Weights> scored;  // the weights best_mse belongs to
  double best_mse = kInf;
  int generation = 0;
  const bool done = search.evolve(budget, evaluate, [&] { return cancelled(options); }, [&] {
    ++generation;
    const Weights best = weights_of(search.incumbent());
    if (scored != best) {
      // Eq. 21 unweighted, whatever cost_weights shape the fitness (as the swarm's record).
      scored = best;
      const SimulationResult run = simulate(model, grid, best);  // the tuner's view
      result.substeps += real_plant_substeps(config, run);
      best_mse = run.outcome == Outcome::completed ? run.mse : kInf;
    }
    const IterationRecord record{generation, best_mse, search.evaluations()};
    result.iterations.push_back(record);
    if (observer.on_iteration) observer.on_iteration(record, generation / episodes);
    record_population(result, observer, search, generation, 0.0);
  });
  result.weights = weights_of(search.incumbent());
  count_search(result, search, kernel_seconds, advances, config);
  for (std::uint64_t s : mpc_substeps) result.substeps += s;
  if (!done) {
    result.outcome = Outcome::cancelled;
    return result;
  }
  if (mpc) {
    // The closed-loop MPC run of the incumbent, as PSO's MPC tuning ends.
    TuningResult run = run_mpc(config, result.weights, observer, options, generations / episodes);
    run.evaluations = result.evaluations;
    run.lone_evaluations = result.lone_evaluations;
    run.kernel_seconds = result.kernel_seconds;
    run.generation_seconds = search.generation_seconds();
    run.recording_seconds = search.recording_seconds();
    run.iterations = std::move(result.iterations);
    run.swarm = std::move(result.swarm);
    run.substeps += result.substeps;
    return run;
  }
  run_tuned_offline(config, grid, observer, options, generations, episodes, result);
  return result;
}

//! The candidates of one batch as the horizon kernels' queue: all there from the start, each
//! claimed once by whichever thread asks first, the plain total kept beside the fitness.
class CandidateQueue final : public detail::ParticleQueue {
 public:
  CandidateQueue(const double* xs, int dimensions, int count, double* fitness, double* plain)
      : xs_(xs), dimensions_(dimensions), count_(count), fitness_(fitness), plain_(plain) {}
  Status claim(int /*stream*/, Claim& claim) override {
    const int p = next_.fetch_add(1, std::memory_order_relaxed);
    if (p >= count_) return Status::finished;
    claim.particle = p;
    claim.dimensions = dimensions_;
    claim.weights = xs_ + static_cast<std::ptrdiff_t>(p) * dimensions_;
    claim.bound = kInf;  // a candidate has no personal best to beat
    return Status::claimed;
  }
  void report(int particle, double fitness, double plain_total) override {
    fitness_[particle] = detail::comparable(fitness);
    if (plain_ != nullptr) plain_[particle] = plain_total;
  }
  void idle(std::uint32_t /*seen*/) override {}  // never called: a claim succeeds or finishes

 private:
  const double* xs_;
  int dimensions_, count_;
  double* fitness_;
  double* plain_;
  std::atomic<int> next_{0};
};

TuningResult tune_online_pagmo(const Config& config, const TuningObserver& observer, const TuningOptions& options) {
  const int horizon = config.tuning.horizon;
  const RunGrid grid = make_run_grid(config, horizon);
  const Reference& ref = grid.reference;
  const int samples = grid.samples;
  const PredictionModel model(config.robot, config.sample_time, config.substeps);
  Config sized = config;  // online_threads counts pso.particles: the population here
  sized.pso.particles = population_size(config);
  const int useful = online_threads(sized, sized.pso.particles);
  PoolChoice choice(options, useful);
  TaskPool& pool = choice.get(options);
  const detail::HorizonShaping shaped = detail::HorizonShaping::of(config.tuning);
  const SimdPath simd = supported_simd(options.simd);
  const int dimensions = config.pso.lower.size();
  std::vector<std::uint64_t> advances(
      static_cast<std::size_t>(std::min({useful, pool.threads(), kMaxSearchThreads})), 0);
  detail::HorizonProblem problem;  // the sample's, set before its search
  double kernel_seconds = 0;
  const detail::BatchFitness evaluate = [&](const double* xs, int count, double* fitness, double* plain) {
    KernelClock clock(kernel_seconds);
    CandidateQueue queue(xs, dimensions, count, fitness, plain);
    pool.run(candidate_streams(pool, simd, count, advances.size()),
             [&](int stream) { detail::evaluate_queue(simd, problem, queue, stream, advances[stream]); });
  };
  const long long budget = tuning_budget(config);
  const long long warmup = static_cast<long long>(config.pso.particles) * config.tuning.warmup_iterations;

  TuningResult result;
  result.warnings = grid.warnings;
  if (observer.on_warnings) observer.on_warnings(grid.warnings);
  result.iterations.reserve(static_cast<std::size_t>(samples));
  result.swarm.reserve(static_cast<std::size_t>(samples));
  result.prediction_horizon = horizon;
  result.predictions.reserve(static_cast<std::size_t>(samples) * horizon);
  detail::PagmoSearch search(config);
  ControllerMemory memory;  // of the real run
  SimulationResult run = detail::run_real_plant(
      config, options.plant_robot ? *options.plant_robot : real_robot(config), grid, samples,
      [&](int k, const RobotState& state, const TrackingError& error) -> std::optional<Torques> {
        if (cancelled(options)) return std::nullopt;
        problem = detail::HorizonProblem{&config, &model, &ref, k, state, Heading::of(state.theta),
                                         error, memory, shaped};
        // The state has moved since the last sample: the population and the incumbent are
        // scored afresh; the optimiser's own state (mean, step size, covariance; sade's F and
        // CR) is carried over by pagmo's memory.
        if (k == 0) {
          search.start(evaluate);
        } else {
          search.rescore(evaluate);
        }
        if (!search.evolve(k == 0 ? warmup : budget, evaluate, [&] { return cancelled(options); }, {})) {
          return std::nullopt;
        }
        const Weights best = weights_of(search.incumbent());
        const double best_mse = shaped.is_plain() ? search.incumbent_fitness() : search.incumbent_plain() / horizon;
        result.iterations.push_back({k + 1, best_mse, search.evaluations()});
        record_population(result, observer, search, k + 1, k * config.sample_time);
        return act_on_best(config, model, ref, k, state, error, best, memory, result, observer);
      },
      [&](const Sample& row) {
        if (observer.on_sample) {
          observer.on_sample(row, static_cast<double>(result.iterations.size()) / samples);
        }
      });
  count_search(result, search, kernel_seconds, advances, config);
  result.substeps += real_plant_substeps(config, run);
  result.substeps += static_cast<std::uint64_t>(result.predictions.size()) * config.substeps;
  adopt_run(result, std::move(run));
  return result;
}

}  // namespace cdnc::detail::tuning_parts
