#include "cdnc/prediction.hpp"

#include <cmath>

namespace cdnc {
namespace {

//! cos δ and sin δ by Taylor polynomials (exact to rounding for |δ| ≤ 0.3, the size of one
//! substep's turn), the library otherwise.
Heading rotation(double delta) {
  if (std::abs(delta) > 0.3) return {std::cos(delta), std::sin(delta)};
  const double z = delta * delta;
  const double sin =
      delta * (1 + z * (-1.0 / 6 + z * (1.0 / 120 + z * (-1.0 / 5040 + z * (1.0 / 362880 + z * (-1.0 / 39916800))))));
  const double cos =
      1 + z * (-0.5 + z * (1.0 / 24 + z * (-1.0 / 720 + z * (1.0 / 40320 + z * (-1.0 / 3628800 + z * (1.0 / 479001600))))));
  return {cos, sin};
}

Heading rotate(const Heading& base, const Heading& by) {
  return {base.cos * by.cos - base.sin * by.sin, base.sin * by.cos + base.cos * by.sin};
}

Heading doubled(const Heading& r) { return {r.cos * r.cos - r.sin * r.sin, 2 * r.sin * r.cos}; }

}  // namespace

Heading Heading::of(double theta) { return {std::cos(theta), std::sin(theta)}; }

PredictionModel::PredictionModel(const RobotParams& robot, double sample_time, int substeps)
    : substeps_(substeps),
      h_(sample_time / substeps),
      accel_per_torque_(1 / (robot.mass * robot.wheel_radius)),
      alpha_per_torque_(robot.track_width / (2 * robot.wheel_radius * robot.inertia)),
      inv_radius_(1 / robot.wheel_radius),
      half_track_(robot.track_width / 2),
      max_wheel_speed_(robot.max_wheel_speed),
      half_radius_(robot.wheel_radius / 2),
      radius_over_track_(robot.wheel_radius / robot.track_width) {}

WheelSpeeds PredictionModel::wheel_speeds(const RobotState& s) const {
  return {(s.v + s.omega * half_track_) * inv_radius_, (s.v - s.omega * half_track_) * inv_radius_};
}

void PredictionModel::clamp(RobotState& s) const {
  const WheelSpeeds w = wheel_speeds(s);
  if (std::abs(w.right) <= max_wheel_speed_ && std::abs(w.left) <= max_wheel_speed_) return;
  const double right = std::fmax(-max_wheel_speed_, std::fmin(w.right, max_wheel_speed_));
  const double left = std::fmax(-max_wheel_speed_, std::fmin(w.left, max_wheel_speed_));
  s.v = half_radius_ * (right + left);
  s.omega = radius_over_track_ * (right - left);
}

void PredictionModel::advance(RobotState& s, Heading& heading, Torques tau) const {
  // With d = 0 and torques held, v and ω ramp linearly, so RK4's stage headings are θ plus
  // known small angles: δ2 = hω/2, δ3 = hω₂/2 and δ4 = 2·δ3 (ω₂ = ω + hα/2), and θ advances
  // by exactly δ4. Rotating cos/sin by those angles replaces four sin/cos calls a substep.
  const double h = h_;
  const double accel = (tau.right + tau.left) * accel_per_torque_;
  const double angular_accel = (tau.right - tau.left) * alpha_per_torque_;
  for (int j = 0; j < substeps_; ++j) {
    const double v_mid = s.v + h / 2 * accel;
    const double v_end = s.v + h * accel;
    const double omega_mid = s.omega + h / 2 * angular_accel;
    const Heading half3 = rotation(h / 2 * omega_mid);
    const Heading r2 = rotate(heading, rotation(h / 2 * s.omega));
    const Heading r3 = rotate(heading, half3);
    const Heading r4 = rotate(heading, doubled(half3));
    s.x += h / 6 * (s.v * heading.cos + 2 * v_mid * (r2.cos + r3.cos) + v_end * r4.cos);
    s.y += h / 6 * (s.v * heading.sin + 2 * v_mid * (r2.sin + r3.sin) + v_end * r4.sin);
    s.theta += h * omega_mid;
    s.v = v_end;
    s.omega += h * angular_accel;
    heading = r4;
    clamp(s);
  }
}

}  // namespace cdnc
