#pragma once
// An equal-budget comparison of optimisers (`cdnc optimizers`, docs/tuning.md, "Optimisers"):
// every optimiser tunes the same configuration once per seed, and the runs are summarised per
// optimiser as final-MSE quartiles, a convergence curve (best so far against evaluations,
// quartiles over seeds) and evaluations per second. The runs are independent, so they can be
// spread over shards (`--shard I/N`) and summarised from their lines.

#include <cstdint>
#include <optional>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/plant/simulation.hpp"
#include "cdnc/tuning/tuning.hpp"

namespace cdnc {

//! One optimiser's run on one seed.
struct OptimizerRun {
  OptimizerKind optimizer = OptimizerKind::pso;
  std::uint64_t seed = 1;
  Outcome outcome = Outcome::completed;
  double mse = 0;                       ///< the tuned run's eq. 21 MSE (+∞ if it diverged)
  std::optional<double> rms_position;   ///< the tuned run's settled RMS position error [m]
  std::uint64_t evaluations = 0;        ///< fitness evaluations spent
  double seconds = 0;                   ///< wall time of the run (the caller measures it) [s]
  //! The convergence curve: (evaluations spent, figure) after each record. Offline the
  //! best-so-far MSE of the search; online the real run's MSE over the samples so far.
  std::vector<std::uint64_t> curve_evaluations;
  std::vector<double> curve_value;
};

//! The run's figures of a tuning result (seconds left 0).
OptimizerRun optimizer_run(const TuningResult& result, std::uint64_t seed);

//! The configuration of one run: `base` with tuning.optimizer and pso.seed set.
Config optimizer_config(const Config& base, OptimizerKind optimizer, std::uint64_t seed);

//! First quartile, median, third quartile (linear interpolation between order statistics,
//! numpy's default); +∞ sorts last. All NaN when `values` is empty.
struct Quartiles {
  double q1 = 0, median = 0, q3 = 0;
};
Quartiles quartiles(std::vector<double> values);

struct OptimizerSummary {
  OptimizerKind optimizer = OptimizerKind::pso;
  int runs = 0;
  int diverged = 0;  ///< runs whose tuned run did not complete
  Quartiles mse, rms_position, evaluations, evaluations_per_second;
  std::vector<double> final_mse;  ///< every run's, ascending (the ECDF)
  std::vector<Quartiles> curve;   ///< at each point of the common grid
};

struct OptimizerStudySummary {
  //! The common grid of the curves: kCurvePoints evaluation counts from the smallest first
  //! record to the largest last record of every run.
  std::vector<double> grid;
  std::vector<OptimizerSummary> optimizers;  ///< in the order first seen in `runs`
};

inline constexpr int kCurvePoints = 25;

//! The summary of the runs (any order; a run's curve value at a grid point is that of its last
//! record at or before it, +∞ before its first).
OptimizerStudySummary summarise_optimizer_runs(const std::vector<OptimizerRun>& runs);

}  // namespace cdnc
