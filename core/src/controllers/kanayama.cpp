// Kanayama, Kimura, Miyazaki, Noguchi (1990), "A stable tracking control method for an
// autonomous mobile robot" (BASELINES.md). Gains k_x [1/s], k_y [1/m²], k_θ [1/m]:
//
//   v_c = v_r cos e_θ + k_x e_x
//   ω_c = ω_r + v_r (k_y e_y + k_θ sin e_θ)
//
// followed by the dynamic inversion with k_v, k_ω. The arithmetic is KanayamaLaw in
// law_lanes.hpp, which the batch kernels share.

#include "cdnc/controllers/laws.hpp"
#include "controllers/law_lanes.hpp"

namespace cdnc {

VelocityCommand kanayama_command(const Weights& gains, const ControlInput& in) {
  const laws::Command<1> c = laws::KanayamaLaw::command<1>(gains, laws::scalar_input(in));
  return {c.v[0], c.omega[0]};
}

}  // namespace cdnc
