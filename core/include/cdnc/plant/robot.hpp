#pragma once
// The differential-drive plant (eqs. 2 and 7): kinematics, torque-driven dynamics, the
// wheel-speed clamp, integrated by classic RK4 with the torques held over each sample.

#include <span>
#include <vector>

#include "cdnc/config.hpp"

namespace cdnc {

struct RobotState {
  double x = 0;     ///< [m]
  double y = 0;     ///< [m]
  double theta = 0; ///< heading [rad], not wrapped
  double v = 0;     ///< linear velocity [m/s]
  double omega = 0; ///< angular velocity [rad/s]
};

//! cos θ and sin θ, carried along with the state so that the plant and the prediction model
//! never call sin/cos for the heading.
struct Heading {
  double cos = 1;
  double sin = 0;
  static Heading of(double theta);
};

struct Torques {
  double right = 0; ///< τ_r [N·m]
  double left = 0;  ///< τ_l [N·m]
};

struct WheelSpeeds {
  double right = 0; ///< [rad/s]
  double left = 0;  ///< [rad/s]
};

//! The robot at rest at the given pose.
RobotState initial_state(const Pose& pose);

//! (v ± ωL/2) / r.
WheelSpeeds wheel_speeds(const RobotParams& robot, const RobotState& state);

bool is_finite(const RobotState& state);

//! Saturates each wheel at ±max_wheel_speed and recomputes v, ω from the clamped wheels.
void clamp_wheel_speeds(const RobotParams& robot, RobotState& state);

//! One RK4 substep of length h in the textbook form (the library's sin/cos at every stage).
//! `d_start`, `d_mid`, `d_end` are the disturbance d(t) at the substep's start, middle and end.
//! Not the plant's arithmetic (advance_sample is): the reference it is tested against.
void rk4_substep(const RobotParams& robot, RobotState& state, Torques torques, double h,
                 double d_start, double d_mid, double d_end);

//! d(t) at each substep's start, middle and end: entries 3·(k·substeps + j) + {0, 1, 2} hold
//! d at t, t + h/2 and t + h with t = k·Ts + j·h, for samples k < samples and substeps j.
std::vector<double> disturbance_table(const Disturbance& disturbance, double sample_time,
                                      int substeps, int samples);

//! Advances the real plant over sample k (torques held), using the run's disturbance table.
//! `heading` must hold cos/sin of state.theta (Heading::of at the run's start) and is kept in
//! step with it. The batch kernels' arithmetic with one lane (core/src/plant_lanes.hpp), so a
//! lone run and an offline episode lane give the same bits; within ~1e-11 of rk4_substep's.
void advance_sample(const RobotParams& robot, RobotState& state, Heading& heading, Torques torques,
                    double sample_time, int substeps, std::span<const double> disturbance,
                    int k);

}  // namespace cdnc
