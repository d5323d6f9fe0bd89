// The unicycle law of WPILib's RamseteController (BASELINES.md). Gains b [rad²/m²], ζ [1]:
//
//   k   = 2 ζ sqrt(ω_r² + b v_r²)
//   v_c = v_r cos e_θ + k e_x
//   ω_c = ω_r + k e_θ + b v_r sinc(e_θ) e_y        sinc(x) = sin(x)/x, sinc(0) = 1
//
// followed by the dynamic inversion with k_v, k_ω (controller.cpp).

#include <cmath>

#include "cdnc/controllers/laws.hpp"
#include "kernels/lanes.hpp"

namespace cdnc {
VelocityCommand ramsete_command(const Weights& gains, const ControlInput& in) {
  const double b = gains[0], zeta = gains[1];
  const TrackingError& e = in.error;
  const double k = 2 * zeta * std::sqrt(in.omega_ref * in.omega_ref + b * in.v_ref * in.v_ref);
  // The batch kernels' sin/cos of the wrapped heading error, so that a lone run and a kernel
  // lane give the same bits.
  lanes::Real<1> sin, cos;
  lanes::sincos_wrapped<1>(lanes::Real<1>{e.theta}, sin, cos);
  const double sinc = e.theta == 0 ? 1.0 : sin[0] / e.theta;
  return {in.v_ref * cos[0] + k * e.x, in.omega_ref + k * e.theta + b * in.v_ref * sinc * e.y};
}

}  // namespace cdnc
