#pragma once
// pagmo2's optimisers (cmaes, xnes, sade) as a search over a controller's parameters whose
// fitness the project's batch kernels compute (docs/tuning.md, "Optimisers").
//
// pagmo 2.18's cmaes, xnes and sade take no batch evaluator: they call problem::fitness() once
// a candidate, in turn. A generation's candidates, though, are drawn before any of them is
// scored (cmaes, xnes; sade's DE/rand variants with jDE adaptation), from the algorithm's state
// and its random stream alone. So each generation runs twice:
// - a copy of the algorithm (its state and random stream) and of the population evolves one
//   generation against a recording problem that notes every candidate and scores it +∞;
// - the recorded candidates are scored at once by the batch kernels (BatchFitness, on the
//   pool's threads, SIMD lanes);
// - the algorithm itself evolves that generation against a replaying problem that answers
//   each candidate from the batch, after checking it is bit for bit the one recorded.
// A candidate that differs from the recording (a variant that reads its own generation's
// fitness, e.g. sade's DE/best) is scored alone, by the same kernels: the result is the same,
// only slower (`misses` counts them). Every fitness depends on the candidate alone, so a run is
// the same for any thread count.

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "cdnc/config.hpp"

namespace cdnc::detail {

//! Fills fitness[i] for the `count` candidates of `dimensions` values each laid out one after
//! another from `xs` (lower is better; NaN counts as +∞), and, if `plain` is not null,
//! plain[i] with the same candidate's unshaped figure (online: eq. 21's plain sum over the
//! horizon).
using BatchFitness = std::function<void(const double* xs, int count, double* fitness, double* plain)>;

//! The population's state after a generation (or a sample's search).
struct PopulationSpread {
  double best = 0, mean = 0, worst = 0, diversity = 0;  ///< as SwarmSpread (swarm.hpp)
};

class PagmoSearch {
 public:
  //! The configured optimiser (tuning.optimizer, not pso) over the box of config.pso, seeded
  //! by pso.seed.
  explicit PagmoSearch(const Config& config);
  ~PagmoSearch();
  PagmoSearch(const PagmoSearch&) = delete;
  PagmoSearch& operator=(const PagmoSearch&) = delete;

  //! The initial population, uniform in the box, scored (its size in evaluations).
  void start(const BatchFitness& evaluate);
  //! Online: the problem has moved; the population and the incumbent are scored afresh (the
  //! population's size + 1 evaluations) and the incumbent is the best of them.
  void rescore(const BatchFitness& evaluate);
  //! Generations while a whole one fits in `budget` evaluations; after each, on_generation().
  //! Returns false if `stop` said so before a generation (the state then is that of the ones done).
  bool evolve(long long budget, const BatchFitness& evaluate, const std::function<bool()>& stop,
              const std::function<void()>& on_generation);

  int population() const;
  //! The best candidate scored (offline: ever; online: since the last rescore), its fitness and
  //! its plain figure.
  const std::vector<double>& incumbent() const;
  double incumbent_fitness() const;
  double incumbent_plain() const;
  //! Over the current population: fitness best, mean, worst, and the diversity around the
  //! incumbent in box widths.
  PopulationSpread spread() const;
  std::uint64_t evaluations() const;  ///< every fitness computed, rescoring included
  std::uint64_t misses() const;       ///< candidates scored alone (see above)
  //! Wall time [s] of pagmo's own generations (the real pass, less any candidate scored alone)
  //! and of the recording passes, for the overhead benchmark (bench/optimizer_bench.cpp).
  double generation_seconds() const;
  double recording_seconds() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cdnc::detail
