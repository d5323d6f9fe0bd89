#include "cdnc/tuning/swarm.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace cdnc {
namespace {

//! A column of at most kMaxWeights entries, on the stack (the sample loop must not allocate).
using Column = Eigen::Array<double, Eigen::Dynamic, 1, 0, kMaxWeights, 1>;
using ConstColumnMap = Eigen::Map<const Eigen::Array<double, Eigen::Dynamic, 1>>;

void randomise(Swarm::Matrix& matrix, int p, const PsoParams& pso, Random& random) {
  for (int d = 0; d < pso.lower.size(); ++d) {
    matrix(d, p) = pso.lower[d] + random.uniform() * (pso.upper[d] - pso.lower[d]);
  }
}

}  // namespace

Weights Swarm::weights_of(const Matrix& matrix, int p) {
  Weights w(static_cast<int>(matrix.rows()));
  for (int d = 0; d < w.size(); ++d) w[d] = matrix(d, p);
  return w;
}

Swarm make_swarm(const PsoParams& pso, Random& random) {
  Swarm swarm;
  const int dimensions = pso.lower.size();
  swarm.position.resize(dimensions, pso.particles);
  for (int p = 0; p < pso.particles; ++p) randomise(swarm.position, p, pso, random);
  swarm.velocity = Swarm::Matrix::Zero(dimensions, pso.particles);
  swarm.best_position = swarm.position;
  swarm.best_fitness.assign(pso.particles, std::numeric_limits<double>::infinity());
  return swarm;
}

void scatter_swarm(Swarm& swarm, const PsoParams& pso, Random& random, int keep) {
  std::vector<double> draws;
  draw_scatter(swarm.size(), swarm.dimensions(), random, draws);
  scatter_swarm(swarm, pso, draws, keep);
}

void draw_scatter(int particles, int dimensions, Random& random, std::vector<double>& draws) {
  draws.resize(static_cast<std::size_t>(dimensions) * static_cast<std::size_t>(std::max(0, particles - 1)));
  for (double& r : draws) r = random.uniform();
}

void scatter_swarm(Swarm& swarm, const PsoParams& pso, const std::vector<double>& draws, int keep) {
  const double* r = draws.data();
  for (int p = 0; p < swarm.size(); ++p) {
    if (p == keep) continue;
    for (int d = 0; d < swarm.dimensions(); ++d, ++r) {
      swarm.position(d, p) = pso.lower[d] + *r * (pso.upper[d] - pso.lower[d]);
    }
    swarm.velocity.col(p).setZero();
  }
}

void draw_move(int particles, int dimensions, Random& random, std::vector<double>& draws) {
  draws.resize(2 * static_cast<std::size_t>(dimensions) * static_cast<std::size_t>(particles));
  for (int p = 0; p < particles; ++p) {
    double* r1 = draws.data() + 2 * static_cast<std::ptrdiff_t>(dimensions) * p;
    double* r2 = r1 + dimensions;
    for (int d = 0; d < dimensions; ++d) {
      r1[d] = random.uniform();
      r2[d] = random.uniform();
    }
  }
}

void move_particle(Swarm& swarm, const PsoParams& pso, int p, const std::vector<double>& draws) {
  const int dimensions = swarm.dimensions();
  const double* mine = draws.data() + 2 * static_cast<std::ptrdiff_t>(dimensions) * p;
  const ConstColumnMap r1(mine, dimensions), r2(mine + dimensions, dimensions);
  const ConstColumnMap lower(pso.lower.data(), dimensions), upper(pso.upper.data(), dimensions);
  const Column v_max = pso.velocity_clamp * (upper - lower);
  auto y = swarm.position.col(p);
  auto v = swarm.velocity.col(p);
  // The personal bests do not change during a move (offer() comes after scoring), so the
  // global best is read in place.
  v = pso.inertia * v + pso.c1 * r1 * (swarm.best_position.col(p) - y) +
      pso.c2 * r2 * (swarm.best_position.col(swarm.best) - y);
  v = v.max(-v_max).min(v_max);  // std::clamp, for lower ≤ upper
  y = (y + v).max(lower).min(upper);
}

void move_swarm(Swarm& swarm, const PsoParams& pso, const std::vector<double>& draws) {
  for (int p = 0; p < swarm.size(); ++p) move_particle(swarm, pso, p, draws);
}

void move_swarm(Swarm& swarm, const PsoParams& pso, Random& random) {
  std::vector<double> draws;
  draw_move(swarm.size(), swarm.dimensions(), random, draws);
  move_swarm(swarm, pso, draws);
}

void offer(Swarm& swarm, int p, double fitness) {
  if (fitness < swarm.best_fitness[p]) {
    swarm.best_fitness[p] = fitness;
    swarm.best_position.col(p) = swarm.position.col(p);
  }
}

void pick_global_best(Swarm& swarm) {
  swarm.best = static_cast<int>(
      std::min_element(swarm.best_fitness.begin(), swarm.best_fitness.end()) - swarm.best_fitness.begin());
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
  const auto global = swarm.best_position.col(swarm.best);
  double sum = 0, worst = -std::numeric_limits<double>::infinity(), distances = 0;
  for (int p = 0; p < particles; ++p) {
    const double f = swarm.best_fitness[p];
    sum += f;
    worst = std::max(worst, f);
    double squares = 0;
    for (int d = 0; d < dimensions; ++d) {
      const double u = (swarm.position(d, p) - global(d)) * inverse_width[d];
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


}  // namespace cdnc
