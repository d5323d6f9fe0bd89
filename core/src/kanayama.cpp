// Kanayama, Kimura, Miyazaki, Noguchi (1990), "A stable tracking control method for an
// autonomous mobile robot" (BASELINES.md). Gains k_x [1/s], k_y [1/m²], k_θ [1/m]:
//
//   v_c = v_r cos e_θ + k_x e_x
//   ω_c = ω_r + v_r (k_y e_y + k_θ sin e_θ)
//
// followed by the dynamic inversion with k_v, k_ω (controller.cpp).

#include <cmath>

#include "cdnc/laws.hpp"

namespace cdnc {

VelocityCommand kanayama_command(const Weights& gains, const ControlInput& in) {
  const double k_x = gains[0], k_y = gains[1], k_theta = gains[2];
  const TrackingError& e = in.error;
  return {in.v_ref * std::cos(e.theta) + k_x * e.x,
          in.omega_ref + in.v_ref * (k_y * e.y + k_theta * std::sin(e.theta))};
}

}  // namespace cdnc
