#include "cdnc/swarm.hpp"

#include <algorithm>
#include <limits>

namespace cdnc {
namespace {

Weights random_position(const PsoParams& pso, Random& random) {
  Weights y(pso.lower.size());
  for (int d = 0; d < y.size(); ++d) y[d] = pso.lower[d] + random.uniform() * (pso.upper[d] - pso.lower[d]);
  return y;
}

}  // namespace

Swarm make_swarm(const PsoParams& pso, Random& random) {
  Swarm swarm;
  swarm.position.resize(pso.particles);
  swarm.velocity.assign(pso.particles, Weights(pso.lower.size()));
  for (Weights& y : swarm.position) y = random_position(pso, random);
  swarm.best_position = swarm.position;
  swarm.best_fitness.assign(pso.particles, std::numeric_limits<double>::infinity());
  return swarm;
}

void scatter_swarm(Swarm& swarm, const PsoParams& pso, Random& random, int keep) {
  for (int p = 0; p < swarm.size(); ++p) {
    if (p == keep) continue;
    swarm.position[p] = random_position(pso, random);
    swarm.velocity[p] = Weights(pso.lower.size());
  }
}

void draw_move(int particles, int dimensions, Random& random, std::vector<double>& draws) {
  draws.resize(2 * static_cast<std::size_t>(dimensions) * static_cast<std::size_t>(particles));
  for (double& r : draws) r = random.uniform();
}

void move_particle(Swarm& swarm, int p, const PsoParams& pso, const double* draws, const Weights& global) {
  Weights& y = swarm.position[p];
  Weights& v = swarm.velocity[p];
  const Weights& personal = swarm.best_position[p];
  for (int d = 0; d < y.size(); ++d) {
    const double r1 = draws[2 * d];
    const double r2 = draws[2 * d + 1];
    const double v_max = pso.velocity_clamp * (pso.upper[d] - pso.lower[d]);
    v[d] = pso.inertia * v[d] + pso.c1 * r1 * (personal[d] - y[d]) + pso.c2 * r2 * (global[d] - y[d]);
    v[d] = std::clamp(v[d], -v_max, v_max);
    y[d] = std::clamp(y[d] + v[d], pso.lower[d], pso.upper[d]);
  }
}

void offer(Swarm& swarm, int p, double fitness) {
  if (fitness < swarm.best_fitness[p]) {
    swarm.best_fitness[p] = fitness;
    swarm.best_position[p] = swarm.position[p];
  }
}

void pick_global_best(Swarm& swarm) {
  swarm.best = static_cast<int>(
      std::min_element(swarm.best_fitness.begin(), swarm.best_fitness.end()) - swarm.best_fitness.begin());
}

void move_swarm(Swarm& swarm, const PsoParams& pso, Random& random) {
  std::vector<double> draws;
  const int dimensions = swarm.dimensions();
  draw_move(swarm.size(), dimensions, random, draws);
  const Weights global = swarm.global_best();
  for (int p = 0; p < swarm.size(); ++p) {
    move_particle(swarm, p, pso, &draws[2 * static_cast<std::size_t>(dimensions) * p], global);
  }
}

void update_bests(Swarm& swarm, const std::vector<double>& fitness) {
  for (int p = 0; p < swarm.size(); ++p) offer(swarm, p, fitness[p]);
  pick_global_best(swarm);
}

void rescore_bests(Swarm& swarm, const std::vector<double>& fitness) {
  swarm.best_fitness = fitness;
  pick_global_best(swarm);
}

}  // namespace cdnc
