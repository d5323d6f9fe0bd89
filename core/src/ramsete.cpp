// The unicycle law of WPILib's RamseteController (BASELINES.md). Gains b [rad²/m²], ζ [1]:
//
//   k   = 2 ζ sqrt(ω_r² + b v_r²)
//   v_c = v_r cos e_θ + k e_x
//   ω_c = ω_r + k e_θ + b v_r sinc(e_θ) e_y        sinc(x) = sin(x)/x, sinc(0) = 1
//
// followed by the dynamic inversion with k_v, k_ω (controller.cpp).

#include <cmath>

#include "cdnc/laws.hpp"

namespace cdnc {
namespace {

double sinc(double x) { return x == 0 ? 1.0 : std::sin(x) / x; }

}  // namespace

VelocityCommand ramsete_command(const Weights& gains, const ControlInput& in) {
  const double b = gains[0], zeta = gains[1];
  const TrackingError& e = in.error;
  const double k = 2 * zeta * std::sqrt(in.omega_ref * in.omega_ref + b * in.v_ref * in.v_ref);
  return {in.v_ref * std::cos(e.theta) + k * e.x,
          in.omega_ref + k * e.theta + b * in.v_ref * sinc(e.theta) * e.y};
}

}  // namespace cdnc
