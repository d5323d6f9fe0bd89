#pragma once
// The per-sample laws, each written once over L lanes (kernels/lanes.hpp):
// - The scalar controllers (L = 1: kanayama.cpp, ramsete.cpp, cdnc_network.cpp, controller.cpp)
//   and the batch kernels (kernels/horizon_kernel.hpp, episode_kernel.hpp) call the same
//   arithmetic, so a lone run and a kernel lane give the same bits.
// - Each law is a type. CdncLaw is the network of eqs. 11–20. KanayamaLaw and RamseteLaw
//   (BASELINES.md) give a velocity command (v_c, ω_c), which dynamic_inversion turns into
//   torques with the gains k_v, k_ω at the law's own indices.
// - with_law is the one switch over the kind. It calls f(law) with the kind's law type and
//   throws for mpc, which is no law of the state. It has no default case, so -Wswitch names a
//   kind that is added to ControllerKind but not here.
// - Gains are read as gains[d]: a Weights (doubles) on the scalar path, or an array of lanes
//   holding gain d of every lane in gains[d] in the kernels.

#include <stdexcept>

#include "cdnc/config.hpp"
#include "cdnc/controllers/controller.hpp"
#include "kernels/lanes.hpp"

namespace cdnc::laws {

template <int L>
using Real = lanes::Real<L>;

//! The tracking error of eqs. 8–10, lane by lane.
template <int L>
struct Error {
  Real<L> x, y, theta;
};

//! What a baseline reads at a sample besides its gains.
template <int L>
struct Input {
  Error<L> error;
  Real<L> v_ref, omega_ref;  ///< v_r(k) [m/s], ω_r(k) [rad/s]
  Real<L> v, omega;          ///< the robot's own [m/s], [rad/s]
};

//! A baseline's velocity command (v_c, ω_c).
template <int L>
struct Command {
  Real<L> v, omega;
};

//! Torques, lane by lane, before the actuator limit.
template <int L>
struct LaneTorques {
  Real<L> right, left;
};

//! The CDNC (eqs. 11–20): the network's τ(k) from e(k), e(k−1) and τ(k−1), before the actuator
//! limit. Weights v11 v12 v13 v24 v25 v26 v37 v38 v39 w11 w12 w13 w21 w22 w23 M1 M2.
struct CdncLaw {
  template <int L, class Gains>
  static CDNC_LANES_INLINE LaneTorques<L> torques(const Gains& w, const Error<L>& e, const Error<L>& p,
                                                  Real<L> right_prev, Real<L> left_prev) {
    using lanes::bipolar_sigmoid;
    const auto o_x = bipolar_sigmoid<L>(e.x * w[0] + (e.x + p.x) * w[1] + (e.x - p.x) * w[2]);  // eqs. 11, 14
    const auto o_y = bipolar_sigmoid<L>(e.y * w[3] + (e.y + p.y) * w[4] + (e.y - p.y) * w[5]);  // eqs. 12, 15
    const auto o_theta =
        bipolar_sigmoid<L>(e.theta * w[6] + (e.theta + p.theta) * w[7] + (e.theta - p.theta) * w[8]);  // 13, 16
    const auto net1 = o_x * w[9] + o_y * w[10] + o_theta * w[11];   // eq. 17
    const auto net2 = o_x * w[12] + o_y * w[13] + o_theta * w[14];  // eq. 18
    return {net1 + w[15] * right_prev, net2 + w[16] * left_prev};   // eqs. 19–20
  }
};

//! Kanayama et al. 1990; gains k_x [1/s], k_y [1/m²], k_θ [1/m], then k_v, k_ω.
struct KanayamaLaw {
  static constexpr int kV = 3, kOmega = 4;  ///< where the inversion's gains sit
  template <int L, class Gains>
  static CDNC_LANES_INLINE Command<L> command(const Gains& gains, const Input<L>& in) {
    Real<L> sin, cos;
    lanes::sincos_wrapped<L>(in.error.theta, sin, cos);
    return {in.v_ref * cos + gains[0] * in.error.x,
            in.omega_ref + in.v_ref * (gains[1] * in.error.y + gains[2] * sin)};
  }
};

//! WPILib's RamseteController law; gains b [rad²/m²], ζ [1], then k_v, k_ω.
struct RamseteLaw {
  static constexpr int kV = 2, kOmega = 3;  ///< where the inversion's gains sit
  template <int L, class Gains>
  static CDNC_LANES_INLINE Command<L> command(const Gains& gains, const Input<L>& in) {
    const Error<L>& e = in.error;
    Real<L> sin, cos;
    lanes::sincos_wrapped<L>(e.theta, sin, cos);
    const auto b = gains[0];
    const Real<L> k = 2 * gains[1] * lanes::sqrt<L>(in.omega_ref * in.omega_ref + b * in.v_ref * in.v_ref);
    const Real<L> sinc = e.theta == 0 ? lanes::broadcast<L>(1.0) : sin / e.theta;  // sinc(0) = 1
    return {in.v_ref * cos + k * e.x, in.omega_ref + k * e.theta + b * in.v_ref * sinc * e.y};
  }
};

//! Velocity command to torques (BASELINES.md): a = k_v (v_c − v), α = k_ω (ω_c − ω), and
//! v̇ = (τ_r + τ_l)/(m r), ω̇ = L (τ_r − τ_l)/(2 r I) (MODEL.md) solved for the torques, before
//! the actuator limit.
template <int L, class Gain>
CDNC_LANES_INLINE LaneTorques<L> dynamic_inversion(const RobotParams& robot, const Gain& k_v, const Gain& k_omega,
                                                   const Command<L>& command, Real<L> v, Real<L> omega) {
  const double r = robot.wheel_radius;
  const Real<L> linear = robot.mass * r * (k_v * (command.v - v));
  const Real<L> angular = 2 * r * robot.inertia * (k_omega * (command.omega - omega)) / robot.track_width;
  return {(linear + angular) / 2, (linear - angular) / 2};
}

//! A baseline's torques: its command, then the inversion with its own k_v, k_ω.
template <class Law, int L, class Gains>
CDNC_LANES_INLINE LaneTorques<L> baseline_torques(const RobotParams& robot, const Gains& gains, const Input<L>& in) {
  return dynamic_inversion<L>(robot, gains[Law::kV], gains[Law::kOmega], Law::template command<L>(gains, in), in.v,
                              in.omega);
}

//! The scalar path's error and input as one lane.
inline Error<1> scalar_error(const TrackingError& e) { return {Real<1>{e.x}, Real<1>{e.y}, Real<1>{e.theta}}; }
inline Input<1> scalar_input(const ControlInput& in) {
  return {scalar_error(in.error), Real<1>{in.v_ref}, Real<1>{in.omega_ref}, Real<1>{in.v}, Real<1>{in.omega}};
}

//! Calls f(law) with the law of `kind`: the one place that picks it.
template <class F>
CDNC_LANES_INLINE decltype(auto) with_law(ControllerKind kind, F&& f) {
  switch (kind) {
    case ControllerKind::cdnc: return f(CdncLaw{});
    case ControllerKind::kanayama: return f(KanayamaLaw{});
    case ControllerKind::ramsete: return f(RamseteLaw{});
    case ControllerKind::mpc: break;
  }
  // MPC is no law of the state: simulate() and tune() run it through cdnc/controllers/mpc.hpp.
  throw std::logic_error("controller.kind mpc has no per-sample law (run it with simulate_mpc)");
}

}  // namespace cdnc::laws
