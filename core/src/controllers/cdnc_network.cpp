// The cognitive dynamic neural controller (MODEL.md, eqs. 11–20). With the 17 weights
// v11 v12 v13 v24 v25 v26 v37 v38 v39 w11 w12 w13 w21 w22 w23 M1 M2 and e(k−1), τ(k−1) from
// the memory:
//
//   in_x = e_x v11 + (e_x + e_x(k−1)) v12 + (e_x − e_x(k−1)) v13          eqs. 11–13
//   (in_y with v24 v25 v26, in_θ with v37 v38 v39)
//   o_i  = 2 / (1 + e^(−in_i)) − 1 = tanh(in_i / 2)                          eqs. 14–16
//   net1 = o_x w11 + o_y w12 + o_θ w13,  net2 = o_x w21 + o_y w22 + o_θ w23  eqs. 17–18
//   τ_r  = net1 + M1 τ_r(k−1),           τ_l  = net2 + M2 τ_l(k−1)           eqs. 19–20

#include "cdnc/controllers/laws.hpp"
#include "kernels/lanes.hpp"

namespace cdnc {
namespace {

//! Bipolar sigmoid 2/(1+e^(−x)) − 1 (eqs. 14–16): the batch kernels' (lanes.hpp, within ~2e-16
//! of tanh(x/2)), so a lone run and a kernel lane with the same weights give the same bits.
double bipolar_sigmoid(double x) { return lanes::bipolar_sigmoid<1>(lanes::Real<1>{x})[0]; }

//! One input neuron (eqs. 11–13): the error, its sum and its difference with the last one.
double neuron_input(double e, double e_prev, double w_error, double w_sum, double w_diff) {
  return e * w_error + (e + e_prev) * w_sum + (e - e_prev) * w_diff;
}

}  // namespace

Torques cdnc_network(const Weights& w, const TrackingError& e, ControllerMemory& memory,
                     double torque_limit) {
  const TrackingError& prev = memory.error;
  const double o_x = bipolar_sigmoid(neuron_input(e.x, prev.x, w[0], w[1], w[2]));
  const double o_y = bipolar_sigmoid(neuron_input(e.y, prev.y, w[3], w[4], w[5]));
  const double o_theta = bipolar_sigmoid(neuron_input(e.theta, prev.theta, w[6], w[7], w[8]));
  const double net1 = o_x * w[9] + o_y * w[10] + o_theta * w[11];   // eq. 17
  const double net2 = o_x * w[12] + o_y * w[13] + o_theta * w[14];  // eq. 18
  const Torques requested{net1 + w[15] * memory.torques.right,     // eq. 19
                          net2 + w[16] * memory.torques.left};     // eq. 20
  // The network remembers what the actuator applied, not what it asked for.
  memory = {e, saturate(requested, torque_limit)};
  return requested;
}

}  // namespace cdnc
