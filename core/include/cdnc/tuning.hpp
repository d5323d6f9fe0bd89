#pragma once
// Tuning a controller's parameters (the CDNC's 17 weights or a baseline's gains) by global-best
// PSO (eqs. 22–23): offline over whole episodes, or online (the paper's mode) over a receding
// horizon at every sample.

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/simulation.hpp"

namespace cdnc {

//! Offline: one entry per PSO iteration, the best-so-far MSE (never increasing).
//! Online: one entry per sample, the best particle's predicted mean cost over the horizon.
struct IterationRecord {
  int iteration = 0; ///< 1-based
  double best_mse = 0;
};

//! Progress reports; either may be empty. Called on the thread that runs tune().
struct TuningObserver {
  //! Once per real sample, as the tuned controller drives the plant. `progress` ∈ [0, 1].
  std::function<void(const Sample&, double progress)> on_sample;
  //! Once per offline PSO iteration (online runs report per sample instead).
  std::function<void(const IterationRecord&, double progress)> on_iteration;
};

class TaskPool;

struct TuningOptions {
  int threads = 0; ///< particle-evaluation threads; 0 = one per hardware core (without `pool`)
  TaskPool* pool = nullptr; ///< shared evaluation threads (e.g. of a server); null = a pool of
                            ///< `threads` for this run alone
  const std::atomic<bool>* cancel = nullptr; ///< checked between iterations and samples
  //! The real plant's robot, if not config.robot (a study's mismatch): the controller, the
  //! offline episodes and the online prediction model keep config.robot.
  const RobotParams* plant_robot = nullptr;
};

struct TuningResult {
  std::vector<Sample> samples;             ///< the tuned run of the real plant
  std::vector<IterationRecord> iterations; ///< see IterationRecord
  ControllerKind kind = ControllerKind::cdnc; ///< the controller tuned
  Weights weights;                         ///< offline: the best; online: those of the last sample
  double mse = 0;                          ///< eq. 21, unweighted, over the samples taken
  Outcome outcome = Outcome::completed;
  Metrics metrics;                         ///< the scorecard of `samples`
  std::uint64_t substeps = 0; ///< RK4 substeps integrated, plant and prediction model together
};

//! Runs the configured tuning. The result is bit for bit the same for any `threads`.
//! Throws ConfigError for a configuration validate_for_tuning() rejects.
TuningResult tune(const Config& config, const TuningObserver& observer = {},
                  const TuningOptions& options = {});

}  // namespace cdnc
