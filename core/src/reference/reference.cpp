#include "cdnc/reference/reference.hpp"

#include <cmath>
#include <numbers>

#include "cdnc/reference/reference_steps.hpp"
#include "cdnc/reference/waypoints.hpp"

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
  std::vector<double> x(points), y(points);
  for (int k = 0; k < points; ++k) {
    const ReferencePoint p = reference_position(trajectory, k * sample_time);
    x[k] = p.x;
    y[k] = p.y;
  }
  // Eq. 26 read as atan2 of the forward difference, unwrapped so each step is at most π.
  return reference_from_headings(x, y, unwrapped_headings(x, y), robot, sample_time, samples);
}

}  // namespace cdnc
