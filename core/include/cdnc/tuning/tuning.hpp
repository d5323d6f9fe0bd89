#pragma once
// Tuning a controller's parameters (the CDNC's 17 weights or a baseline's gains) by global-best
// PSO (eqs. 22–23): offline over whole episodes, or online (the paper's mode) over a receding
// horizon at every sample.

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/kernels/simd.hpp"
#include "cdnc/plant/simulation.hpp"

namespace cdnc {

//! Offline: one entry per PSO iteration, the best-so-far MSE (never increasing).
//! Online: one entry per sample, the best particle's predicted mean cost over the horizon.
//! Any optimiser: offline one entry per generation (a PSO iteration is one), online per sample.
struct IterationRecord {
  int iteration = 0; ///< 1-based
  double best_mse = 0;
  std::uint64_t evaluations = 0; ///< fitness evaluations spent up to and including this entry
};

//! The swarm's state after one offline PSO iteration, or after one online sample's search.
//! The fitness figures are over the personal bests (what the swarm remembers), in the units
//! of the fitness it minimises: offline the episode's weighted MSE, online the weighted
//! predicted cost over the horizon divided by H (cost_weights shape both). A personal best
//! whose evaluation diverged counts as +∞, so mean and worst are +∞ then.
struct SwarmRecord {
  int iteration = 0;        ///< offline: the PSO iteration (1-based); online: the sample k + 1
  double t = 0;             ///< online: t_k of the sample the search was for [s]; offline 0
  double best_fitness = 0;  ///< the global best's fitness
  double mean_fitness = 0;  ///< mean over particles
  double worst_fitness = 0; ///< the highest personal best
  //! Mean over particles of the RMS over dimensions of (position − global best) / box width:
  //! 0 when the swarm sits on its best, about 0.4 for a swarm spread uniformly over the box.
  double diversity = 0;
  Weights best_weights;     ///< the global best
};

//! Progress reports; any may be empty. Called on the thread that runs tune().
struct TuningObserver {
  //! Once per real sample, as the tuned controller drives the plant. `progress` ∈ [0, 1].
  std::function<void(const Sample&, double progress)> on_sample;
  //! Once per offline PSO iteration (online runs report per sample instead).
  std::function<void(const IterationRecord&, double progress)> on_iteration;
  //! Once per offline PSO iteration (after on_iteration) and once per online sample (before
  //! that sample's on_sample); never for the samples of the offline run with the best weights.
  std::function<void(const SwarmRecord&)> on_swarm;
  //! Once, before the first sample: the reference's feasibility warnings (maybe none).
  std::function<void(const std::vector<Warning>&)> on_warnings;
  //! Kind mpc: once per real sample, before its on_sample, with the plan solved at it and the
  //! solve's wall time [s] (the one figure of a run that is not deterministic).
  std::function<void(const MpcPlan&, double solve_seconds)> on_plan;
  //! Online tuning of the other kinds: once per sample, before its on_sample, the H positions
  //! the global best predicts at k+1 … k+H (the shape of MpcPlan::path); t = t_k [s].
  std::function<void(double t, const PlanPoint* path, int count)> on_prediction;
};

class TaskPool;

//! The threads one online search scores its swarm on at most, whatever `threads` or the pool
//! offer: each needs a share of the particles, and 16 shares of a 20-particle swarm already
//! hold one or two particles each. A larger pool still serves several runs at once.
inline constexpr int kMaxSearchThreads = 16;

struct TuningOptions {
  int threads = 0; ///< particle-evaluation threads; 0 = one per hardware core (without `pool`);
                  ///< an online search uses at most kMaxSearchThreads of them
  TaskPool* pool = nullptr; ///< shared evaluation threads (e.g. of a server); null = a pool of
                            ///< `threads` for this run alone
  const std::atomic<bool>* cancel = nullptr; ///< checked between iterations and samples
  //! The real plant's robot, if not config.robot (a study's mismatch): the controller, the
  //! offline episodes and the online prediction model keep config.robot.
  const RobotParams* plant_robot = nullptr;
  //! The instruction set of the online batch kernels; every path gives the same result.
  SimdPath simd = SimdPath::automatic;
};

struct TuningResult {
  std::vector<Sample> samples;             ///< the tuned run of the real plant
  std::vector<IterationRecord> iterations; ///< see IterationRecord
  std::vector<SwarmRecord> swarm;          ///< one per offline iteration or online sample
  ControllerKind kind = ControllerKind::cdnc; ///< the controller tuned
  TuningMode mode = TuningMode::online;       ///< how (swarm records are per iteration or sample)
  Weights weights;                         ///< offline: the best; online: those of the last sample
  double mse = 0;                          ///< eq. 21, unweighted, over the samples taken
  Outcome outcome = Outcome::completed;
  Metrics metrics;                         ///< the scorecard of `samples`
  std::uint64_t substeps = 0; ///< RK4 substeps integrated, plant and prediction model together
  std::vector<Warning> warnings; ///< the reference's feasibility warnings (RunGrid::warnings)
  std::vector<MpcPlan> plans; ///< kind mpc: the tuned run's plan at each sample; else empty
  //! Online tuning (kinds but mpc): at each sample k, the global best's predicted positions at
  //! k+1 … k+H (what it expected to happen), flat: sample k's are [k·H, (k+1)·H). Else empty.
  std::vector<PlanPoint> predictions;
  int prediction_horizon = 0; ///< H of `predictions`
  PlantColumns columns;       ///< which of PLANT.md's columns `samples` carry
  OptimizerKind optimizer = OptimizerKind::pso; ///< tuning.optimizer
  //! Fitness evaluations spent: candidates scored, initial population and re-scoring included
  //! (docs/tuning.md, "The budget"); PSO counts every particle scored.
  std::uint64_t evaluations = 0;
  //! pagmo optimisers: candidates that had to be scored alone (pagmo_search.hpp); else 0.
  std::uint64_t lone_evaluations = 0;
  //! Wall time inside the batch kernels' calls [s], for the optimiser-overhead benchmark
  //! (bench/optimizer_bench.cpp): pagmo optimisers and offline PSO; 0 for online PSO, whose
  //! moves run inside the kernels' claims. Like MPC's solve time, not deterministic.
  double kernel_seconds = 0;
  //! pagmo optimisers, for the same benchmark: wall time [s] of pagmo's own generations (its
  //! sampling and update) and of the recording passes (pagmo_search.hpp); else 0.
  double generation_seconds = 0;
  double recording_seconds = 0;
};

//! Runs the configured tuning. The result is bit for bit the same for any `threads`.
//! Throws ConfigError for a configuration validate_for_tuning() rejects.
TuningResult tune(const Config& config, const TuningObserver& observer = {},
                  const TuningOptions& options = {});

//! One entry of a comparison (`cdnc compare`, POST /api/compare): tune(), except for kind mpc
//! with tuning.mode online, which runs MPC with the kind's default weights (MPC optimises
//! online by itself; there is nothing to tune online). Throws ConfigError for a configuration
//! validate_for_comparison() rejects.
TuningResult run_comparison_entry(const Config& config, const TuningObserver& observer = {},
                                  const TuningOptions& options = {});

}  // namespace cdnc
