#pragma once
// The online fitness of L particles at once (MODEL.md's horizon cost, shaped by TuningParams):
// each lane predicts the disturbance-free model H samples ahead from the same state and
// controller memory with its own weights, and adds up its cost. A lane stops counting once its
// total reaches its bound or its prediction diverges (+∞), and the group stops when every lane
// has. Instantiated per instruction set by horizon_batch.cpp.

#include <array>
#include <cstdint>
#include <limits>

#include "cdnc/config.hpp"
#include "cdnc/controller.hpp"
#include "cdnc/prediction.hpp"
#include "cdnc/reference.hpp"
#include "prediction_lanes.hpp"

namespace cdnc::detail {

//! What every particle's horizon shares at sample k.
struct HorizonProblem {
  const Config* config = nullptr;
  const PredictionModel* model = nullptr;
  const Reference* reference = nullptr;  ///< at least k + horizon + 1 samples
  int k = 0;
  RobotState state;         ///< of the real plant at k
  TrackingError error;      ///< at k
  ControllerMemory memory;  ///< of the real run at k
  std::array<double, kCostTerms> cost_weights = {1, 1, 1, 1, 1};
  double terminal_weight = 0;
  double discount = 1;
  double normaliser = 1;  ///< Σ γ^(j−1), j = 1 … H
};

template <int L>
struct LaneError {
  lanes::Real<L> x, y, theta;
};

//! wrap_angle (reference.cpp) in lanes: into (−π, π].
template <int L>
CDNC_LANES_INLINE lanes::Real<L> wrap_angle(lanes::Real<L> angle) {
  constexpr double pi = 3.14159265358979323846;
  return angle - 2 * pi * lanes::ceil<L>((angle - pi) / (2 * pi));
}

//! tracking_error (controller.cpp) in lanes, eqs. 8–10.
template <int L>
CDNC_LANES_INLINE LaneError<L> tracking_error(const Reference& ref, int k, const LaneState<L>& s) {
  const lanes::Real<L> dx = ref.x[k] - s.x;
  const lanes::Real<L> dy = ref.y[k] - s.y;
  return {dx * s.cos + dy * s.sin, dy * s.cos - dx * s.sin, wrap_angle<L>(ref.theta[k] - s.theta)};
}

//! The CDNC's memory in lanes: e(k−1) and the applied τ(k−1).
template <int L>
struct LaneMemory {
  LaneError<L> error;
  lanes::Real<L> right, left;
};

//! cdnc_network (cdnc_network.cpp), eqs. 11–20, then the actuator limit; `w` holds weight d of
//! every lane in w[d].
template <int L>
CDNC_LANES_INLINE void cdnc_torques(const lanes::Real<L>* w, const LaneError<L>& e, LaneMemory<L>& m,
                                    double limit, lanes::Real<L>& right, lanes::Real<L>& left) {
  using lanes::bipolar_sigmoid;
  const LaneError<L>& p = m.error;
  const auto o_x = bipolar_sigmoid<L>(e.x * w[0] + (e.x + p.x) * w[1] + (e.x - p.x) * w[2]);
  const auto o_y = bipolar_sigmoid<L>(e.y * w[3] + (e.y + p.y) * w[4] + (e.y - p.y) * w[5]);
  const auto o_theta =
      bipolar_sigmoid<L>(e.theta * w[6] + (e.theta + p.theta) * w[7] + (e.theta - p.theta) * w[8]);
  const auto net1 = o_x * w[9] + o_y * w[10] + o_theta * w[11];
  const auto net2 = o_x * w[12] + o_y * w[13] + o_theta * w[14];
  right = lanes::clamp<L>(net1 + w[15] * m.right, -limit, limit);
  left = lanes::clamp<L>(net2 + w[16] * m.left, -limit, limit);
  m = {e, right, left};
}

//! A baseline law lane by lane through control() itself: its sin/cos are the library's, and
//! these laws are not the default's hot path.
template <int L>
CDNC_LANES_INLINE void baseline_torques(const HorizonProblem& pb, const Weights* weights, int count,
                                        int k, const LaneState<L>& s, const LaneError<L>& e,
                                        lanes::Real<L>& right, lanes::Real<L>& left) {
  const Reference& ref = *pb.reference;
  for (int l = 0; l < L; ++l) {
    ControllerMemory unused;
    const ControlInput in{{e.x[l], e.y[l], e.theta[l]}, ref.v[k], ref.omega[k], s.v[l], s.omega[l]};
    const Torques tau = control(*pb.config, weights[l < count ? l : 0], in, unused);
    right[l] = tau.right;
    left[l] = tau.left;
  }
}

//! Fitness of particles weights[0 … count−1] (count ≤ L), each bounded by bounds[l] (null: no
//! bound), into fitness[0 … count−1]; adds the samples predicted to `advances`. Lanes past
//! `count` repeat particle 0 and are discarded.
template <int L>
CDNC_LANES_INLINE void horizon_group(const HorizonProblem& pb, int count, const Weights* weights,
                                     const double* bounds, double* fitness, std::uint64_t& advances) {
  using Real = lanes::Real<L>;
  using Mask = lanes::Mask<L>;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Config& config = *pb.config;
  const PredictionModel& model = *pb.model;
  const Reference& ref = *pb.reference;
  const int horizon = config.tuning.horizon;
  const bool network = config.controller.kind == ControllerKind::cdnc;
  const double limit = config.controller.torque_limit;

  std::array<Real, kMaxWeights> w{};  // structure of arrays: weight d of every lane
  Real total_bound;
  for (int l = 0; l < L; ++l) {
    const Weights& mine = weights[l < count ? l : 0];
    for (int d = 0; d < mine.size(); ++d) w[d][l] = mine[d];
    total_bound[l] = (bounds != nullptr && l < count ? bounds[l] : kInf) * pb.normaliser;
  }
  const Heading heading = Heading::of(pb.state.theta);
  LaneState<L> s{lanes::broadcast<L>(pb.state.x),     lanes::broadcast<L>(pb.state.y),
                 lanes::broadcast<L>(pb.state.theta), lanes::broadcast<L>(pb.state.v),
                 lanes::broadcast<L>(pb.state.omega), lanes::broadcast<L>(heading.cos),
                 lanes::broadcast<L>(heading.sin)};
  LaneError<L> e{lanes::broadcast<L>(pb.error.x), lanes::broadcast<L>(pb.error.y),
                 lanes::broadcast<L>(pb.error.theta)};
  LaneMemory<L> memory{{lanes::broadcast<L>(pb.memory.error.x), lanes::broadcast<L>(pb.memory.error.y),
                        lanes::broadcast<L>(pb.memory.error.theta)},
                       lanes::broadcast<L>(pb.memory.torques.right),
                       lanes::broadcast<L>(pb.memory.torques.left)};
  Mask active = Mask{} == 0;
  for (int l = count; l < L; ++l) active[l] = 0;
  Mask predicted{};  // samples each lane advanced
  Real total{};
  double factor = 1;  // γ^(j−1)
  for (int j = 1; j <= horizon; ++j) {
    Real right, left;
    if (network) {
      cdnc_torques<L>(w.data(), e, memory, limit, right, left);
    } else {
      baseline_torques<L>(pb, weights, count, pb.k + j - 1, s, e, right, left);
    }
    advance<L>(model, s, right, left);
    predicted -= active;  // active lanes are all ones: −1
    active &= is_finite<L>(s);
    e = tracking_error<L>(ref, pb.k + j, s);
    const int kj = pb.k + j;
    const Real wheel_right = (s.v + s.omega * model.half_track) * model.inv_radius;
    const Real wheel_left = (s.v - s.omega * model.half_track) * model.inv_radius;
    const Real off_right = ref.wheel_right[kj] - wheel_right;
    const Real off_left = ref.wheel_left[kj] - wheel_left;
    const Real terms[kCostTerms] = {e.x * e.x, e.y * e.y, e.theta * e.theta, off_right * off_right,
                                    off_left * off_left};
    for (int i = 0; i < kCostTerms; ++i) total += factor * pb.cost_weights[i] * terms[i];
    if (j == horizon && pb.terminal_weight > 0) {
      total += factor * pb.terminal_weight * (e.x * e.x + e.y * e.y);
    }
    active &= total < total_bound;
    if (!lanes::any<L>(active)) break;
    factor *= pb.discount;
  }
  const Real result = active ? total / pb.normaliser : lanes::broadcast<L>(kInf);
  for (int l = 0; l < count; ++l) {
    fitness[l] = result[l];
    advances += static_cast<std::uint64_t>(predicted[l]);
  }
}

}  // namespace cdnc::detail
