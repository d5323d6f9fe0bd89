#include "cdnc/reference.hpp"

#include <cmath>
#include <numbers>

#include "cdnc/reference_steps.hpp"
#include "cdnc/waypoints.hpp"

namespace cdnc {

using std::numbers::pi;

ReferencePoint reference_position(const TrajectoryParams& p, double t) {
  switch (p.kind) {
    case TrajectoryKind::paper:  // eqs. 24–25
      return {1.5 * std::cos(pi * t / 60) - std::cos(5 * pi * t / 60),
              1.5 * std::sin(pi * t / 60) - std::sin(4 * pi * t / 60)};
    case TrajectoryKind::circle: {
      const double phase = 2 * pi * t / p.period;
      return {p.radius * std::cos(phase), p.radius * std::sin(phase)};
    }
    case TrajectoryKind::figure_eight: {
      const double phase = 2 * pi * t / p.period;
      return {p.amplitude * std::sin(phase), p.amplitude * std::sin(phase) * std::cos(phase)};
    }
    case TrajectoryKind::waypoints: {  // one point: a spline per call (make_reference builds one per run)
      const auto at = WaypointSpline(p.waypoints).position(t);
      return {at[0], at[1]};
    }
  }
  return {};
}

double wrap_angle(double angle) {
  return angle - 2 * pi * std::ceil((angle - pi) / (2 * pi));
}

Reference make_reference(const TrajectoryParams& trajectory, const RobotParams& robot,
                         double sample_time, int samples) {
  // θ_r(k) needs p_{k+1} and ω_r(k) needs θ_r(k+1): positions run two samples past the end.
  const int points = samples + 2;
  if (trajectory.kind == TrajectoryKind::waypoints) {
    // The spline is solved once here, for the run and its online horizon past the end; only
    // this kind can rest (a zero step), so only it needs PATHS.md's zero-step heading rule.
    std::vector<double> x, y;
    WaypointSpline(trajectory.waypoints).sample(sample_time, points, x, y);
    return reference_from_positions(x, y, robot, sample_time, samples);
  }
  std::vector<ReferencePoint> p(points);
  for (int k = 0; k < points; ++k) p[k] = reference_position(trajectory, k * sample_time);

  // Eq. 26 read as atan2 of the forward difference, unwrapped so each step is at most π.
  std::vector<double> heading(samples + 1);
  for (int k = 0; k <= samples; ++k) {
    const double raw = std::atan2(p[k + 1].y - p[k].y, p[k + 1].x - p[k].x);
    heading[k] = k == 0 ? raw : raw + 2 * pi * std::round((heading[k - 1] - raw) / (2 * pi));
  }

  Reference ref;
  ref.x.resize(samples);
  ref.y.resize(samples);
  ref.theta.assign(heading.begin(), heading.begin() + samples);
  ref.v.resize(samples);
  ref.omega.resize(samples);
  ref.wheel_right.resize(samples);
  ref.wheel_left.resize(samples);
  const double half_track = robot.track_width / 2;
  for (int k = 0; k < samples; ++k) {
    ref.x[k] = p[k].x;
    ref.y[k] = p[k].y;
    ref.v[k] = std::hypot(p[k + 1].x - p[k].x, p[k + 1].y - p[k].y) / sample_time;
    ref.omega[k] = (heading[k + 1] - heading[k]) / sample_time;
    ref.wheel_right[k] = (ref.v[k] + ref.omega[k] * half_track) / robot.wheel_radius;
    ref.wheel_left[k] = (ref.v[k] - ref.omega[k] * half_track) / robot.wheel_radius;
  }
  return ref;
}

}  // namespace cdnc
