#pragma once
// The controllers: what every law sees at a sample (the tracking error of eqs. 8–10, the
// reference velocities, the robot's own), the one place that picks the law by controller.kind,
// the actuator limit, and the per-sample cost (eq. 21). The laws live one to a file
// (cdnc_network.cpp, kanayama.cpp, ramsete.cpp); their declarations are in laws.hpp.

#include "cdnc/config.hpp"
#include "cdnc/reference/reference.hpp"
#include "cdnc/plant/robot.hpp"

namespace cdnc {

//! Pose error in the robot's frame (eqs. 8–10), e_θ wrapped into (−π, π].
struct TrackingError {
  double x = 0;     ///< e_x [m]
  double y = 0;     ///< e_y [m]
  double theta = 0; ///< e_θ [rad]
};

//! What the CDNC's recurrent network remembers between samples: e(k−1) and the applied τ(k−1).
//! The baselines have no memory and leave it alone.
struct ControllerMemory {
  TrackingError error;
  Torques torques;
};

//! Everything a law reads at sample k.
struct ControlInput {
  TrackingError error;
  double v_ref = 0;     ///< v_r(k) [m/s]
  double omega_ref = 0; ///< ω_r(k) [rad/s]
  double v = 0;         ///< the robot's v [m/s]
  double omega = 0;     ///< the robot's ω [rad/s]
};

TrackingError tracking_error(const Reference& reference, int k, const RobotState& state);

//! Same as tracking_error with cos θ and sin θ already known.
TrackingError tracking_error(const Reference& reference, int k, const RobotState& state,
                             double cos_theta, double sin_theta);

//! The law's input at sample k.
inline ControlInput control_input(const Reference& reference, int k, const RobotState& state,
                                  const TrackingError& error) {
  return {error, reference.v[k], reference.omega[k], state.v, state.omega};
}

//! The torques the configured law (config.controller.kind) asks for, before the actuator
//! limit. `weights` has the kind's length. Updates the CDNC's `memory` to (e(k), clamped τ(k)).
Torques requested_torques(const Config& config, const Weights& weights, const ControlInput& input,
                          ControllerMemory& memory);

//! requested_torques clamped to ±controller.torque_limit: the torques applied.
Torques control(const Config& config, const Weights& weights, const ControlInput& input,
                ControllerMemory& memory);

//! Clamps both torques to ±limit.
Torques saturate(Torques torques, double limit);

//! Either torque beyond ±limit (the actuator will clamp it).
inline bool exceeds(Torques torques, double limit) {
  return torques.right > limit || torques.right < -limit || torques.left > limit ||
         torques.left < -limit;
}

//! The five terms of c(k) (eq. 21) at sample k, in the order of TuningParams::cost_weights.
std::array<double, kCostTerms> cost_terms(const Reference& reference, int k,
                                          const TrackingError& error, const WheelSpeeds& wheels);

//! c(k): the unweighted sum of the terms.
double sample_cost(const std::array<double, kCostTerms>& terms);

}  // namespace cdnc
