#include "cdnc/controller.hpp"

#include <algorithm>
#include <cmath>

namespace cdnc {
namespace {

//! Bipolar sigmoid 2/(1+e^(−x)) − 1 (eqs. 14–16), written as tanh(x/2) so it cannot overflow.
double bipolar_sigmoid(double x) { return std::tanh(x / 2); }

//! One input neuron (eqs. 11–13): the error, its sum and its difference with the last one.
double neuron_input(double e, double e_prev, double w_error, double w_sum, double w_diff) {
  return e * w_error + (e + e_prev) * w_sum + (e - e_prev) * w_diff;
}

}  // namespace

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

Torques control(const Weights& w, const TrackingError& e, ControllerMemory& memory,
                double torque_limit) {
  const TrackingError& prev = memory.error;
  const double o_x = bipolar_sigmoid(neuron_input(e.x, prev.x, w[0], w[1], w[2]));
  const double o_y = bipolar_sigmoid(neuron_input(e.y, prev.y, w[3], w[4], w[5]));
  const double o_theta = bipolar_sigmoid(neuron_input(e.theta, prev.theta, w[6], w[7], w[8]));
  const double net1 = o_x * w[9] + o_y * w[10] + o_theta * w[11];   // eq. 17
  const double net2 = o_x * w[12] + o_y * w[13] + o_theta * w[14];  // eq. 18
  const Torques tau = saturate({net1 + w[15] * memory.torques.right,    // eq. 19
                                net2 + w[16] * memory.torques.left},    // eq. 20
                               torque_limit);
  memory = {e, tau};
  return tau;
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
