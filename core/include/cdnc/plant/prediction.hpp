#pragma once
// The disturbance-free model online tuning predicts with: the plant's equations with d = 0,
// arranged for speed, since it integrates millions of samples per run. Agrees with
// advance_sample (disturbance zero) to ~1e-12.

#include "cdnc/config.hpp"
#include "cdnc/plant/robot.hpp"

namespace cdnc {

//! The model's constants, derived once from the robot; public because the batch kernels
//! (core/src/prediction_lanes.hpp) integrate the same equations over many particles at once.
struct PredictionModel {
  PredictionModel(const RobotParams& robot, double sample_time, int substeps);

  //! One sample with the torques held: `substeps` RK4 steps and the wheel clamp after each.
  //! `heading` must hold cos/sin of state.theta and is kept in step with it.
  void advance(RobotState& state, Heading& heading, Torques torques) const;

  int substeps;
  double h;                 ///< substep [s]
  double accel_per_torque;  ///< 1 / (m r)
  double alpha_per_torque;  ///< L / (2 r I)
  double inv_radius;        ///< 1 / r
  double half_track;        ///< L / 2
  double max_wheel_speed;
  double half_radius;       ///< r / 2
  double radius_over_track; ///< r / L
};

}  // namespace cdnc
