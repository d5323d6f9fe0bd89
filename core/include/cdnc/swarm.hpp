#pragma once
// Global-best particle swarm (eqs. 22–23) over the 17 controller weights. The swarm only moves
// and keeps score; the caller evaluates fitness (lower is better), so evaluation can run in
// parallel while every random draw stays on one thread, in a fixed order.

#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/random.hpp"

namespace cdnc {

struct Swarm {
  std::vector<Weights> position;       ///< Y, eq. 23
  std::vector<Weights> velocity;       ///< V, eq. 22
  std::vector<Weights> best_position;  ///< Xp_best
  std::vector<double> best_fitness;    ///< fitness of best_position (+∞ until scored)
  int best = 0;                        ///< index of G_best in best_position
  int size() const { return static_cast<int>(position.size()); }
  const Weights& global_best() const { return best_position[best]; }
  double global_best_fitness() const { return best_fitness[best]; }
};

//! Positions uniform in the box, velocities zero, personal bests = positions, unscored.
Swarm make_swarm(const PsoParams& pso, Random& random);

//! Sends every particle but `keep` to a fresh random position in the box, at rest; the
//! personal bests stay. Online tuning uses it to keep the swarm exploring as the robot moves.
void scatter_swarm(Swarm& swarm, const PsoParams& pso, Random& random, int keep);

//! Eqs. 22–23 with per-dimension r1, r2 ∈ [0, 1): velocities clamped to ±velocity_clamp × range,
//! positions clamped to the box.
void move_swarm(Swarm& swarm, const PsoParams& pso, Random& random);

//! Takes the fitness of every current position: a strictly better one becomes the personal
//! best; the global best is the first of the lowest personal bests.
void update_bests(Swarm& swarm, const std::vector<double>& fitness);

//! Replaces every personal best's score (the problem changed under the swarm) and picks the
//! global best again.
void rescore_bests(Swarm& swarm, const std::vector<double>& fitness);

}  // namespace cdnc
