// The cognitive dynamic neural controller (MODEL.md, eqs. 11–20). With the 17 weights
// v11 v12 v13 v24 v25 v26 v37 v38 v39 w11 w12 w13 w21 w22 w23 M1 M2 and e(k−1), τ(k−1) from
// the memory:
//
//   in_x = e_x v11 + (e_x + e_x(k−1)) v12 + (e_x − e_x(k−1)) v13          eqs. 11–13
//   (in_y with v24 v25 v26, in_θ with v37 v38 v39)
//   o_i  = 2 / (1 + e^(−in_i)) − 1 = tanh(in_i / 2)                          eqs. 14–16
//   net1 = o_x w11 + o_y w12 + o_θ w13,  net2 = o_x w21 + o_y w22 + o_θ w23  eqs. 17–18
//   τ_r  = net1 + M1 τ_r(k−1),           τ_l  = net2 + M2 τ_l(k−1)           eqs. 19–20
//
// The arithmetic is CdncLaw in law_lanes.hpp, which the batch kernels share. Its sigmoid is
// lanes.hpp's 2/(1+e^(−x)) − 1, within ~2e-16 of tanh(x/2).

#include "cdnc/controllers/laws.hpp"
#include "controllers/law_lanes.hpp"

namespace cdnc {

Torques cdnc_network(const Weights& w, const TrackingError& e, ControllerMemory& memory,
                     double torque_limit) {
  const laws::LaneTorques<1> tau = laws::CdncLaw::torques<1>(
      w, laws::scalar_error(e), laws::scalar_error(memory.error), laws::Real<1>{memory.torques.right},
      laws::Real<1>{memory.torques.left});
  const Torques requested{tau.right[0], tau.left[0]};
  // The network remembers what the actuator applied, not what it asked for.
  memory = {e, saturate(requested, torque_limit)};
  return requested;
}

}  // namespace cdnc
