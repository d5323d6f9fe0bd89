// The unicycle law of WPILib's RamseteController (BASELINES.md). Gains b [rad²/m²], ζ [1]:
//
//   k   = 2 ζ sqrt(ω_r² + b v_r²)
//   v_c = v_r cos e_θ + k e_x
//   ω_c = ω_r + k e_θ + b v_r sinc(e_θ) e_y        sinc(x) = sin(x)/x, sinc(0) = 1
//
// followed by the dynamic inversion with k_v, k_ω. The arithmetic is RamseteLaw in
// law_lanes.hpp, which the batch kernels share.

#include "cdnc/controllers/laws.hpp"
#include "controllers/law_lanes.hpp"

namespace cdnc {

VelocityCommand ramsete_command(const Weights& gains, const ControlInput& in) {
  const laws::Command<1> c = laws::RamseteLaw::command<1>(gains, laws::scalar_input(in));
  return {c.v[0], c.omega[0]};
}

}  // namespace cdnc
