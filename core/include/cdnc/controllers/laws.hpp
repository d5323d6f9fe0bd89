#pragma once
// The control laws, one file each: the CDNC (MODEL.md, eqs. 11–20) and the two baselines of
// BASELINES.md, whose kinematic laws feed a shared dynamic inversion. Pick one through
// requested_torques (controller.hpp), not directly.

#include "cdnc/controllers/controller.hpp"

namespace cdnc {

//! The CDNC (cdnc_network.cpp): eqs. 11–20 before the actuator limit. Sets `memory` to
//! (e(k), τ(k) clamped to ±torque_limit), what the network remembers as τ(k−1).
Torques cdnc_network(const Weights& w, const TrackingError& error, ControllerMemory& memory,
                     double torque_limit);

//! A baseline's velocity command (v_c, ω_c).
struct VelocityCommand {
  double v = 0;     ///< [m/s]
  double omega = 0; ///< [rad/s]
};

//! Kanayama et al. 1990 (kanayama.cpp); gains k_x k_y k_θ k_v k_ω.
VelocityCommand kanayama_command(const Weights& gains, const ControlInput& input);

//! WPILib's RamseteController law (ramsete.cpp); gains b ζ k_v k_ω.
VelocityCommand ramsete_command(const Weights& gains, const ControlInput& input);

//! Velocity command to torques (controller.cpp): a = k_v (v_c − v), α = k_ω (ω_c − ω),
//! τ_r,l = (m r a ± 2 r I α / L) / 2, before the actuator limit.
Torques dynamic_inversion(const RobotParams& robot, double k_v, double k_omega,
                          VelocityCommand command, double v, double omega);

}  // namespace cdnc
