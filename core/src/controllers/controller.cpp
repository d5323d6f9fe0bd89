#include "cdnc/controllers/controller.hpp"

#include "cdnc/controllers/laws.hpp"
#include "controllers/law_lanes.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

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

// The law of controller.kind, through the one switch over the kind (laws::with_law).
Torques requested_torques(const Config& config, const Weights& w, const ControlInput& in,
                          ControllerMemory& memory) {
  return laws::with_law(config.controller.kind, [&](auto law) -> Torques {
    using Law = decltype(law);
    if constexpr (std::is_same_v<Law, laws::CdncLaw>) {
      return cdnc_network(w, in.error, memory, config.controller.torque_limit);
    } else {
      const laws::LaneTorques<1> tau = laws::baseline_torques<Law, 1>(config.robot, w, laws::scalar_input(in));
      return {tau.right[0], tau.left[0]};
    }
  });
}

Torques control(const Config& config, const Weights& w, const ControlInput& in,
                ControllerMemory& memory) {
  return saturate(requested_torques(config, w, in, memory), config.controller.torque_limit);
}

Torques dynamic_inversion(const RobotParams& robot, double k_v, double k_omega,
                          VelocityCommand command, double v, double omega) {
  const laws::LaneTorques<1> tau = laws::dynamic_inversion<1>(
      robot, k_v, k_omega, laws::Command<1>{laws::Real<1>{command.v}, laws::Real<1>{command.omega}},
      laws::Real<1>{v}, laws::Real<1>{omega});
  return {tau.right[0], tau.left[0]};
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
