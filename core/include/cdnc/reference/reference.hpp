#pragma once
// The reference path (eqs. 24–26 and the other kinds of MODEL.md), sampled on the run's grid
// t_k = k·Ts, with heading, velocities and reference wheel speeds derived by finite differences.

#include <vector>

#include "cdnc/config.hpp"

namespace cdnc {

struct ReferencePoint {
  double x = 0;
  double y = 0;
};

//! The path's position at time t [s]. A waypoint path solves its spline on every call: for
//! many times, sample a WaypointSpline (make_reference builds one per run).
ReferencePoint reference_position(const TrajectoryParams& trajectory, double t);

//! Columnar reference for samples k = 0 … size−1.
struct Reference {
  std::vector<double> x, y;            ///< p_k [m]
  std::vector<double> theta;           ///< θ_r(k), unwrapped along k [rad]
  std::vector<double> v, omega;        ///< v_r(k) [m/s], ω_r(k) [rad/s]
  std::vector<double> wheel_right;     ///< ω_rr(k) [rad/s]
  std::vector<double> wheel_left;      ///< ω_rl(k) [rad/s]
  int size() const { return static_cast<int>(x.size()); }
};

//! The reference for `samples` samples; past the run's end the path's formula simply continues
//! (a closed waypoint path laps, an open one rests at its last point with PATHS.md's zero-step
//! heading rule), so ask for N + horizon samples when predicting ahead.
Reference make_reference(const TrajectoryParams& trajectory, const RobotParams& robot,
                         double sample_time, int samples);

//! Wraps an angle into (−π, π].
double wrap_angle(double angle);

}  // namespace cdnc
