#pragma once
// The cognitive dynamic neural controller (eqs. 8–20) and the per-sample cost (eq. 21).

#include "cdnc/config.hpp"
#include "cdnc/reference.hpp"
#include "cdnc/robot.hpp"

namespace cdnc {

//! Pose error in the robot's frame (eqs. 8–10), e_θ wrapped into (−π, π].
struct TrackingError {
  double x = 0;     ///< e_x [m]
  double y = 0;     ///< e_y [m]
  double theta = 0; ///< e_θ [rad]
};

//! What the recurrent network remembers between samples: e(k−1) and the applied τ(k−1).
struct ControllerMemory {
  TrackingError error;
  Torques torques;
};

TrackingError tracking_error(const Reference& reference, int k, const RobotState& state);

//! Same as tracking_error with cos θ and sin θ already known.
TrackingError tracking_error(const Reference& reference, int k, const RobotState& state,
                             double cos_theta, double sin_theta);

//! Eqs. 11–20: the torques at this sample, clamped to ±torque_limit. Updates `memory` to
//! (e(k), clamped τ(k)) for the next sample.
Torques control(const Weights& weights, const TrackingError& error, ControllerMemory& memory,
                double torque_limit);

//! Clamps both torques to ±limit.
Torques saturate(Torques torques, double limit);

//! The five terms of c(k) (eq. 21) at sample k, in the order of TuningParams::cost_weights.
std::array<double, kCostTerms> cost_terms(const Reference& reference, int k,
                                          const TrackingError& error, const WheelSpeeds& wheels);

//! c(k): the unweighted sum of the terms.
double sample_cost(const std::array<double, kCostTerms>& terms);

}  // namespace cdnc
