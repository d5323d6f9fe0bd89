#include "cdnc/controllers/controller.hpp"

#include "cdnc/controllers/laws.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cdnc {

TrackingError tracking_error(const Reference& ref, int k, const RobotState& s, double cos_theta,
                             double sin_theta) {
  const double dx = ref.x[k] - s.x;
  const double dy = ref.y[k] - s.y;
  return {dx * cos_theta + dy * sin_theta,  // eq. 8
          dy * cos_theta - dx * sin_theta,  // eq. 9
          wrap_angle(ref.theta[k] - s.theta)};  // eq. 10, wrapped
}

TrackingError tracking_error(const Reference& ref, int k, const RobotState& s) {
  return tracking_error(ref, k, s, std::cos(s.theta), std::sin(s.theta));
}

Torques saturate(Torques tau, double limit) {
  return {std::clamp(tau.right, -limit, limit), std::clamp(tau.left, -limit, limit)};
}

// The one place that picks the law. The baselines' gains end with k_v, k_ω of the inversion.
Torques requested_torques(const Config& config, const Weights& w, const ControlInput& in,
                          ControllerMemory& memory) {
  switch (config.controller.kind) {
    case ControllerKind::kanayama:
      return dynamic_inversion(config.robot, w[3], w[4], kanayama_command(w, in), in.v, in.omega);
    case ControllerKind::ramsete:
      return dynamic_inversion(config.robot, w[2], w[3], ramsete_command(w, in), in.v, in.omega);
    case ControllerKind::mpc:
      // MPC is no law of the state: simulate() and tune() run it through cdnc/mpc.hpp.
      throw std::logic_error("controller.kind mpc has no per-sample law (run it with simulate_mpc)");
    case ControllerKind::cdnc:
      break;
  }
  return cdnc_network(w, in.error, memory, config.controller.torque_limit);
}

Torques control(const Config& config, const Weights& w, const ControlInput& in,
                ControllerMemory& memory) {
  return saturate(requested_torques(config, w, in, memory), config.controller.torque_limit);
}

// BASELINES.md: the velocity loop's accelerations, then v̇ = (τ_r + τ_l)/(m r) and
// ω̇ = L (τ_r − τ_l)/(2 r I) (MODEL.md) solved for the torques.
Torques dynamic_inversion(const RobotParams& robot, double k_v, double k_omega,
                          VelocityCommand command, double v, double omega) {
  const double a = k_v * (command.v - v);
  const double alpha = k_omega * (command.omega - omega);
  const double r = robot.wheel_radius;
  const double linear = robot.mass * r * a;
  const double angular = 2 * r * robot.inertia * alpha / robot.track_width;
  return {(linear + angular) / 2, (linear - angular) / 2};
}

std::array<double, kCostTerms> cost_terms(const Reference& ref, int k, const TrackingError& e,
                                          const WheelSpeeds& wheels) {
  const double right = ref.wheel_right[k] - wheels.right;
  const double left = ref.wheel_left[k] - wheels.left;
  return {e.x * e.x, e.y * e.y, e.theta * e.theta, right * right, left * left};
}

double sample_cost(const std::array<double, kCostTerms>& terms) {
  return terms[0] + terms[1] + terms[2] + terms[3] + terms[4];
}

}  // namespace cdnc
