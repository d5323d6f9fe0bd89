#pragma once
// Whether two tuning results are the same bit for bit: samples, best-MSE series, swarm records,
// weights, MSE, plans and predictions (the claims of determinism across threads and SIMD paths).

#include <cstring>

#include "cdnc/tuning/tuning.hpp"

namespace cdnc::testing {

//! The same double bit for bit (so NaN equals itself and 0 differs from −0).
inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

//! The same elements, byte for byte (any container with data() and size()); two empty ones are the same (memcmp must not see their
//! null data pointers).
template <class Container>
bool same_bytes(const Container& a, const Container& b) {
  return a.size() == b.size() &&
         (a.size() == 0 || std::memcmp(a.data(), b.data(), a.size() * sizeof(*a.data())) == 0);
}

inline bool same_bits(const TuningResult& a, const TuningResult& b) {
  if (a.samples.size() != b.samples.size() || a.iterations.size() != b.iterations.size()) return false;
  if (!same_bytes(a.samples, b.samples)) return false;
  for (std::size_t i = 0; i < a.iterations.size(); ++i) {
    if (std::memcmp(&a.iterations[i].best_mse, &b.iterations[i].best_mse, sizeof(double)) != 0) return false;
  }
  if (a.swarm.size() != b.swarm.size()) return false;
  for (std::size_t i = 0; i < a.swarm.size(); ++i) {
    const SwarmRecord& x = a.swarm[i];
    const SwarmRecord& y = b.swarm[i];
    const double xs[] = {x.t, x.best_fitness, x.mean_fitness, x.worst_fitness, x.diversity};
    const double ys[] = {y.t, y.best_fitness, y.mean_fitness, y.worst_fitness, y.diversity};
    if (x.iteration != y.iteration || std::memcmp(xs, ys, sizeof xs) != 0 || !(x.best_weights == y.best_weights)) {
      return false;
    }
  }
  // Kind mpc's plans and online tuning's predictions are part of the deterministic result too.
  if (a.plans.size() != b.plans.size() || a.predictions.size() != b.predictions.size()) return false;
  if (!same_bytes(a.predictions, b.predictions)) return false;
  for (std::size_t i = 0; i < a.plans.size(); ++i) {
    const MpcPlan& x = a.plans[i];
    const MpcPlan& y = b.plans[i];
    const double xs[] = {x.t, x.objective};
    const double ys[] = {y.t, y.objective};
    if (x.iterations != y.iterations || std::memcmp(xs, ys, sizeof xs) != 0 ||
        !same_bytes(x.torques, y.torques) || !same_bytes(x.path, y.path)) {
      return false;
    }
  }
  return same_bytes(a.weights, b.weights) &&
         std::memcmp(&a.mse, &b.mse, sizeof(double)) == 0 && a.substeps == b.substeps;
}

}  // namespace cdnc::testing
