#pragma once
// The offline fitness of many particles, L at a time: each lane runs its particle's whole
// episode of the real plant with the disturbance (simulation.cpp's episode_cost) and stops
// early once the running total reaches the particle's bound or the plant diverges (+∞); then
// it takes the next unclaimed particle. Instantiated per instruction set by horizon_batch.cpp.

#include <cstdint>
#include <limits>

#include "cdnc/plant/simulation.hpp"
#include "kernels/horizon_kernel.hpp"
#include "kernels/plant_lanes.hpp"

namespace cdnc::detail {

//! What every particle's episode shares.
struct EpisodeProblem {
  const Config* config = nullptr;
  const RunGrid* grid = nullptr;
};

//! Scores particles of `batch` by whole episodes until none is left unclaimed, and adds the
//! samples advanced to `advances`.
template <int L>
CDNC_LANES_INLINE void episode_stream(const EpisodeProblem& pb, const HorizonBatch& batch,
                                      std::uint64_t& advances) {
  using Real = lanes::Real<L>;
  using Mask = lanes::Mask<L>;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Config& config = *pb.config;
  const Reference& ref = pb.grid->reference;
  const double* table = pb.grid->disturbance.data();
  const int samples = pb.grid->samples;
  const int substeps = config.substeps;
  const double h = config.sample_time / substeps;
  const PlantConstants plant(config.robot);
  const auto& cost_weights = config.tuning.cost_weights;

  const RobotState start = initial_state(config.initial_pose);
  const Heading heading = Heading::of(start.theta);
  auto take = [&](Lanes<L>& lanes, int l) {  // the episode's start, with a fresh memory
    return claim<L>(batch, lanes, l, 0, samples, start, heading, {}, {});
  };
  Lanes<L> a;
  bool any_live = false;
  for (int l = 0; l < L; ++l) any_live |= take(a, l);
  while (any_live) {
    // Sample k of each lane: its error and cost.
    LaneState<L>& s = a.state;
    const LaneReference<L> at(ref, a.sample);
    a.error = tracking_error<L>(at, s);
    const LaneError<L>& e = a.error;
    const Real off_right = at.wheel_right - (s.v + s.omega * plant.half_track) / plant.radius;
    const Real off_left = at.wheel_left - (s.v - s.omega * plant.half_track) / plant.radius;
    const Real terms[kCostTerms] = {e.x * e.x, e.y * e.y, e.theta * e.theta, off_right * off_right,
                                    off_left * off_left};
    // The sample's cost first, then the running total: with cost_weights all 1 these are
    // sample_cost and run_real_plant's sum, so the fitness is the run's MSE bit for bit.
    Real cost = cost_weights[0] * terms[0];
    for (int i = 1; i < kCostTerms; ++i) cost += cost_weights[i] * terms[i];
    a.total += cost;
    Mask last;
    for (int l = 0; l < L; ++l) last[l] = a.sample[l] + 1 == samples ? -1 : 0;
    const Mask over = a.total >= a.total_bound;
    const Mask scored = a.live & (over | last);
    // The others go on to k + 1.
    Real right, left;
    laws::with_law(config.controller.kind, [&](auto law) {
      lane_torques<L>(law, config, ref, a.w.data(), a.sample, s, e, a.memory, right, left);
    });
    plant_sample<L>(plant, s, right, left, h, substeps, table, a.sample);
    const Mask advanced = a.live & ~scored;
    a.predicted -= advanced;
    for (int l = 0; l < L; ++l) a.sample[l] += advanced[l] != 0;
    const Mask diverged = advanced & ~is_finite<L>(s);
    const Mask done = scored | diverged;
    if (!lanes::any<L>(done)) continue;
    const Real fitness = (over | diverged) ? lanes::broadcast<L>(kInf) : a.total / samples;
    auto give = [&](const Lanes<L>& lanes, int l, double f) { batch.fitness[lanes.particle[l]] = f; };
    any_live = hand_over<L>(a, done, fitness, advances, give, take);
  }
}

}  // namespace cdnc::detail
