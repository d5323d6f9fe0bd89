// Kanayama, Kimura, Miyazaki, Noguchi (1990), "A stable tracking control method for an
// autonomous mobile robot" (BASELINES.md). Gains k_x [1/s], k_y [1/m²], k_θ [1/m]:
//
//   v_c = v_r cos e_θ + k_x e_x
//   ω_c = ω_r + v_r (k_y e_y + k_θ sin e_θ)
//
// followed by the dynamic inversion with k_v, k_ω (controller.cpp).

#include "cdnc/controllers/laws.hpp"
#include "kernels/lanes.hpp"

namespace cdnc {

VelocityCommand kanayama_command(const Weights& gains, const ControlInput& in) {
  const double k_x = gains[0], k_y = gains[1], k_theta = gains[2];
  const TrackingError& e = in.error;
  // The batch kernels' sin/cos of the wrapped heading error, so that a lone run and a kernel
  // lane give the same bits.
  lanes::Real<1> sin, cos;
  lanes::sincos_wrapped<1>(lanes::Real<1>{e.theta}, sin, cos);
  return {in.v_ref * cos[0] + k_x * e.x, in.omega_ref + in.v_ref * (k_y * e.y + k_theta * sin[0])};
}

}  // namespace cdnc
