#pragma once
// Global-best particle swarm (eqs. 22–23) over a controller's parameters, with as many
// dimensions as the PSO box has. The swarm only moves and keeps score; the caller evaluates
// fitness (lower is better), so evaluation can run in parallel while every random draw stays
// on one thread, in a fixed order.

#include <vector>

#include <Eigen/Core>

#include "cdnc/config.hpp"
#include "cdnc/random.hpp"

namespace cdnc {

struct Swarm {
  //! dimensions × particles: column p is particle p, contiguous, so the batch kernels read a
  //! particle's parameters in place and the moves are whole-array operations.
  using Matrix = Eigen::Array<double, Eigen::Dynamic, Eigen::Dynamic>;
  Matrix position;                     ///< Y, eq. 23
  Matrix velocity;                     ///< V, eq. 22
  Matrix best_position;                ///< Xp_best
  std::vector<double> best_fitness;    ///< fitness of best_position (+∞ until scored)
  int best = 0;                        ///< index of G_best in best_position
  int size() const { return static_cast<int>(position.cols()); }
  int dimensions() const { return static_cast<int>(position.rows()); }
  Weights global_best() const { return weights_of(best_position, best); }
  double global_best_fitness() const { return best_fitness[best]; }
  //! Column p of one of the matrices as a controller's parameters.
  static Weights weights_of(const Matrix& matrix, int p);
};

//! Positions uniform in the box, velocities zero, personal bests = positions, unscored.
Swarm make_swarm(const PsoParams& pso, Random& random);

//! Sends every particle but `keep` to a fresh random position in the box, at rest; the
//! personal bests stay. Online tuning uses it to keep the swarm exploring as the robot moves.
void scatter_swarm(Swarm& swarm, const PsoParams& pso, Random& random, int keep);

//! The draws of one scatter_swarm apart from the arithmetic (as draw_move for a move): the
//! `dimensions` uniforms of each of particles − 1 particles, in order.
void draw_scatter(int particles, int dimensions, Random& random, std::vector<double>& draws);

//! scatter_swarm with the draws of draw_scatter: the same positions as drawing them in place.
void scatter_swarm(Swarm& swarm, const PsoParams& pso, const std::vector<double>& draws, int keep);

//! Draws the random factors of one move of the whole swarm into `draws`: r1, r2 ∈ [0, 1) for
//! each particle and dimension, drawn in that order and laid out per particle as its r1 for
//! every dimension, then its r2 (contiguous, so the move is whole-column arithmetic). Drawing them apart from the arithmetic lets the
//! particles move on any thread while the numbers stay those of one sequential stream.
void draw_move(int particles, int dimensions, Random& random, std::vector<double>& draws);


//! A strictly better fitness makes the particle's position its personal best.
void offer(Swarm& swarm, int p, double fitness);

//! The global best: the first of the lowest personal bests.
void pick_global_best(Swarm& swarm);

//! Eqs. 22–23 for particle p alone with its r1, r2 from draw_move's `draws`, towards the
//! global best: velocity clamped to ±velocity_clamp × range, position clamped to the box.
//! Particles may move on different threads at once; nothing else may change the swarm then.
void move_particle(Swarm& swarm, const PsoParams& pso, int p, const std::vector<double>& draws);

//! Every particle moved (draw_move, then move_particle for each).
void move_swarm(Swarm& swarm, const PsoParams& pso, Random& random);

//! move_particle for every particle with the draws of draw_move.
void move_swarm(Swarm& swarm, const PsoParams& pso, const std::vector<double>& draws);

//! Every particle offered its fitness, then pick_global_best.
void update_bests(Swarm& swarm, const std::vector<double>& fitness);

//! Fitness statistics over the personal bests (+∞ counts as is) and the diversity of the
//! positions around the global best, each dimension divided by the box width (a dimension of
//! zero width adds 0); see SwarmRecord.
struct SwarmSpread {
  double best = 0, mean = 0, worst = 0, diversity = 0;
};
SwarmSpread swarm_spread(const Swarm& swarm, const PsoParams& pso);

}  // namespace cdnc
