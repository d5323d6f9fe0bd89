#include "cdnc/plant/robot.hpp"

#include <algorithm>
#include <cmath>

#include "kernels/plant_lanes.hpp"

namespace cdnc {
namespace {

struct Derivative {
  double x, y, theta, v, omega;
};

//! Eqs. 2 and 7 with the disturbance d on v and ω.
Derivative derivative(const RobotState& s, double cos_theta, double sin_theta, double accel,
                      double angular_accel, double d) {
  return {(s.v + d) * cos_theta, (s.v + d) * sin_theta, s.omega + d, accel, angular_accel};
}

RobotState advanced(const RobotState& s, const Derivative& k, double h) {
  return {s.x + h * k.x, s.y + h * k.y, s.theta + h * k.theta, s.v + h * k.v, s.omega + h * k.omega};
}

Derivative derivative_at(const RobotState& s, double accel, double angular_accel, double d) {
  return derivative(s, std::cos(s.theta), std::sin(s.theta), accel, angular_accel, d);
}

}  // namespace

Heading Heading::of(double theta) { return {std::cos(theta), std::sin(theta)}; }

RobotState initial_state(const Pose& pose) { return {pose.x, pose.y, pose.theta, 0.0, 0.0}; }

WheelSpeeds wheel_speeds(const RobotParams& robot, const RobotState& s) {
  const double half_track = robot.track_width / 2;
  return {(s.v + s.omega * half_track) / robot.wheel_radius,
          (s.v - s.omega * half_track) / robot.wheel_radius};
}

bool is_finite(const RobotState& s) {
  return std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(s.theta) && std::isfinite(s.v) &&
         std::isfinite(s.omega);
}

void clamp_wheel_speeds(const RobotParams& robot, RobotState& s) {
  const WheelSpeeds w = wheel_speeds(robot, s);
  const double right = std::clamp(w.right, -robot.max_wheel_speed, robot.max_wheel_speed);
  const double left = std::clamp(w.left, -robot.max_wheel_speed, robot.max_wheel_speed);
  s.v = robot.wheel_radius * (right + left) / 2;
  s.omega = robot.wheel_radius * (right - left) / robot.track_width;
}

void rk4_substep(const RobotParams& robot, RobotState& s, Torques tau, double h, double d_start,
                 double d_mid, double d_end) {
  const double accel = (tau.right + tau.left) / (robot.mass * robot.wheel_radius);  // eq. 7
  const double angular_accel =
      robot.track_width * (tau.right - tau.left) / (2 * robot.wheel_radius * robot.inertia);
  const Derivative k1 = derivative_at(s, accel, angular_accel, d_start);
  const Derivative k2 = derivative_at(advanced(s, k1, h / 2), accel, angular_accel, d_mid);
  const Derivative k3 = derivative_at(advanced(s, k2, h / 2), accel, angular_accel, d_mid);
  const Derivative k4 = derivative_at(advanced(s, k3, h), accel, angular_accel, d_end);
  s.x += h / 6 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x);
  s.y += h / 6 * (k1.y + 2 * k2.y + 2 * k3.y + k4.y);
  s.theta += h / 6 * (k1.theta + 2 * k2.theta + 2 * k3.theta + k4.theta);
  s.v += h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v);
  s.omega += h / 6 * (k1.omega + 2 * k2.omega + 2 * k3.omega + k4.omega);
  clamp_wheel_speeds(robot, s);
}

std::vector<double> disturbance_table(const Disturbance& disturbance, double sample_time,
                                      int substeps, int samples) {
  const double h = sample_time / substeps;
  std::vector<double> table;
  table.reserve(3 * static_cast<std::size_t>(substeps) * samples);
  auto d = [&](double t) { return disturbance.amplitude * std::sin(disturbance.frequency * t); };
  for (int k = 0; k < samples; ++k) {
    for (int j = 0; j < substeps; ++j) {
      const double t = k * sample_time + j * h;  // time runs on from t_k, as MODEL.md says
      table.insert(table.end(), {d(t), d(t + h / 2), d(t + h)});
    }
  }
  return table;
}

void advance_sample(const RobotParams& robot, RobotState& s, Heading& heading, Torques torques,
                    double sample_time, int substeps, std::span<const double> disturbance, int k) {
  using Real = lanes::Real<1>;
  detail::LaneState<1> lane{Real{s.x}, Real{s.y}, Real{s.theta}, Real{s.v}, Real{s.omega},
                            Real{heading.cos}, Real{heading.sin}};
  detail::plant_sample<1>(detail::PlantConstants(robot), lane, Real{torques.right}, Real{torques.left},
                          sample_time / substeps, substeps, disturbance.data(), &k);
  s = {lane.x[0], lane.y[0], lane.theta[0], lane.v[0], lane.omega[0]};
  heading = {lane.cos[0], lane.sin[0]};
}

}  // namespace cdnc
