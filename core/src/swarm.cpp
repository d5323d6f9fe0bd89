#include "cdnc/swarm.hpp"

#include <algorithm>
#include <array>
#include <cmath>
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
  draw_move(swarm.size(), swarm.dimensions(), random, draws);
  move_swarm(swarm, pso, draws);
}

void move_swarm(Swarm& swarm, const PsoParams& pso, const std::vector<double>& draws) {
  const auto dimensions = static_cast<std::size_t>(swarm.dimensions());
  const Weights global = swarm.global_best();  // a copy: personal bests change meanwhile
  for (int p = 0; p < swarm.size(); ++p) {
    move_particle(swarm, p, pso, &draws[2 * dimensions * static_cast<std::size_t>(p)], global);
  }
}

void update_bests(Swarm& swarm, const std::vector<double>& fitness) {
  for (int p = 0; p < swarm.size(); ++p) offer(swarm, p, fitness[p]);
  pick_global_best(swarm);
}

SwarmSpread swarm_spread(const Swarm& swarm, const PsoParams& pso) {
  SwarmSpread spread;
  const int particles = swarm.size();
  if (particles == 0) return spread;
  const int dimensions = swarm.dimensions();
  std::array<double, kMaxWeights> inverse_width{};
  for (int d = 0; d < dimensions; ++d) {
    const double width = pso.upper[d] - pso.lower[d];
    inverse_width[d] = width > 0 ? 1.0 / width : 0.0;
  }
  const Weights& global = swarm.global_best();
  double sum = 0, worst = -std::numeric_limits<double>::infinity(), distances = 0;
  for (int p = 0; p < particles; ++p) {
    const double f = swarm.best_fitness[p];
    sum += f;
    worst = std::max(worst, f);
    const Weights& y = swarm.position[p];
    double squares = 0;
    for (int d = 0; d < dimensions; ++d) {
      const double u = (y[d] - global[d]) * inverse_width[d];
      squares += u * u;
    }
    distances += dimensions > 0 ? std::sqrt(squares / dimensions) : 0.0;
  }
  spread.best = swarm.global_best_fitness();
  spread.mean = sum / particles;
  spread.worst = worst;
  spread.diversity = distances / particles;
  return spread;
}

void rescore_bests(Swarm& swarm, const std::vector<double>& fitness) {
  swarm.best_fitness = fitness;
  pick_global_best(swarm);
}

}  // namespace cdnc
