#pragma once
// The real plant (RK4 with the disturbance on v and ω, the wheel clamp after each substep) for
// L robots at once. cos θ and sin θ are carried along and turned by each stage's small angle
// (prediction_lanes.hpp's polynomial rotation) instead of calling the library four times a
// substep; that is within ~1e-11 of the textbook stages (robot.cpp's rk4_substep) over a run.
// This is the only implementation of the real plant's arithmetic: robot.cpp's advance_sample
// is plant_sample with one lane, so a run of simulate() and an offline episode lane give the
// same bits, and the MSE reported for weights is the fitness the swarm ranked them by.

#include <cstddef>

#include "cdnc/config.hpp"
#include "kernels/prediction_lanes.hpp"

namespace cdnc::detail {

//! The robot's constants in the forms robot.cpp computes with.
struct PlantConstants {
  explicit PlantConstants(const RobotParams& robot)
      : accel_per_torque_sum(robot.mass * robot.wheel_radius),
        alpha_numerator(robot.track_width),
        alpha_denominator(2 * robot.wheel_radius * robot.inertia),
        half_track(robot.track_width / 2),
        radius(robot.wheel_radius),
        track(robot.track_width),
        max_wheel_speed(robot.max_wheel_speed) {}
  double accel_per_torque_sum;  ///< m r: accel = (τ_r + τ_l) / (m r)
  double alpha_numerator;       ///< L
  double alpha_denominator;     ///< 2 r I: α = L (τ_r − τ_l) / (2 r I)
  double half_track;
  double radius;
  double track;
  double max_wheel_speed;
};

//! clamp_wheel_speeds (robot.cpp): v and ω always recomputed from the clamped wheel speeds.
template <int L>
CDNC_LANES_INLINE void clamp_plant_wheels(const PlantConstants& c, LaneState<L>& s) {
  const lanes::Real<L> right = lanes::clamp<L>((s.v + s.omega * c.half_track) / c.radius,
                                               -c.max_wheel_speed, c.max_wheel_speed);
  const lanes::Real<L> left = lanes::clamp<L>((s.v - s.omega * c.half_track) / c.radius,
                                              -c.max_wheel_speed, c.max_wheel_speed);
  s.v = c.radius * (right + left) / 2;
  s.omega = c.radius * (right - left) / c.track;
}

//! One RK4 substep (rk4_substep's stages, robot.cpp) with disturbances d0, d_mid, d_end per lane.
template <int L>
CDNC_LANES_INLINE void plant_substep(const PlantConstants& c, LaneState<L>& s, lanes::Real<L> accel,
                                     lanes::Real<L> angular_accel, double h, lanes::Real<L> d0,
                                     lanes::Real<L> d_mid, lanes::Real<L> d_end) {
  using Real = lanes::Real<L>;
  const LaneHeading<L> heading{s.cos, s.sin};
  // Stage derivatives: x' = (v + d) cos θ, y' = (v + d) sin θ, θ' = ω + d, v' = a, ω' = α.
  const Real v1 = s.v + d0, w1 = s.omega + d0;
  const Real v2 = s.v + h / 2 * accel, omega2 = s.omega + h / 2 * angular_accel;
  const Real v2d = v2 + d_mid, w2 = omega2 + d_mid;
  const LaneHeading<L> r2 = rotate<L>(heading, rotation<L>(h / 2 * w1));       // θ + h/2 k1θ
  const LaneHeading<L> half3 = rotation<L>(h / 2 * w2);                        // k2θ = k3θ
  const LaneHeading<L> r3 = rotate<L>(heading, half3);                         // θ + h/2 k2θ
  const LaneHeading<L> r4 = rotate<L>(heading, doubled<L>(half3));             // θ + h k3θ
  const Real v4 = s.v + h * accel + d_end, w4 = s.omega + h * angular_accel + d_end;
  const Real turn = h / 6 * (w1 + 2 * w2 + 2 * w2 + w4);
  s.x += h / 6 * (v1 * heading.cos + 2 * (v2d * r2.cos) + 2 * (v2d * r3.cos) + v4 * r4.cos);
  s.y += h / 6 * (v1 * heading.sin + 2 * (v2d * r2.sin) + 2 * (v2d * r3.sin) + v4 * r4.sin);
  s.theta += turn;
  s.v += h / 6 * (accel + 2 * accel + 2 * accel + accel);
  s.omega += h / 6 * (angular_accel + 2 * angular_accel + 2 * angular_accel + angular_accel);
  const LaneHeading<L> turned = rotate<L>(heading, rotation<L>(turn));
  s.cos = turned.cos;
  s.sin = turned.sin;
  clamp_plant_wheels<L>(c, s);
}

//! Sample k of each lane (samples[l]) with the torques held: its substeps, each with its three
//! disturbances from `table` (disturbance_table's layout).
template <int L>
CDNC_LANES_INLINE void plant_sample(const PlantConstants& c, LaneState<L>& s, lanes::Real<L> right,
                                    lanes::Real<L> left, double h, int substeps, const double* table,
                                    const int* samples) {
  using Real = lanes::Real<L>;
  const Real accel = (right + left) / c.accel_per_torque_sum;
  const Real angular_accel = c.alpha_numerator * (right - left) / c.alpha_denominator;
  for (int j = 0; j < substeps; ++j) {
    Real d0, d_mid, d_end;
    for (int l = 0; l < L; ++l) {
      const double* d = table + 3 * (static_cast<std::size_t>(samples[l]) * substeps + j);
      d0[l] = d[0];
      d_mid[l] = d[1];
      d_end[l] = d[2];
    }
    plant_substep<L>(c, s, accel, angular_accel, h, d0, d_mid, d_end);
  }
}

}  // namespace cdnc::detail
