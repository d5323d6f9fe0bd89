#include "cdnc/reference/reference_steps.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace cdnc {

using std::numbers::pi;

std::vector<double> step_headings(const std::vector<double>& x, const std::vector<double>& y) {
  const int steps = static_cast<int>(x.size()) - 1;
  std::vector<double> heading(steps > 0 ? steps : 0);
  const auto moves = [&](int k) { return std::hypot(x[k + 1] - x[k], y[k + 1] - y[k]) > kZeroStepLength; };
  const auto raw = [&](int k) { return std::atan2(y[k + 1] - y[k], x[k + 1] - x[k]); };
  int first = 0;  // a path that starts at rest faces its first step
  while (first < steps && !moves(first)) ++first;
  const double start = first < steps ? raw(first) : 0.0;
  for (int k = 0; k < steps; ++k) {
    if (k <= first) {
      heading[k] = start;
    } else if (!moves(k)) {
      heading[k] = heading[k - 1];
    } else {
      // Eq. 26 read as atan2 of the forward difference, unwrapped so each step is at most π.
      const double r = raw(k);
      heading[k] = r + 2 * pi * std::round((heading[k - 1] - r) / (2 * pi));
    }
  }
  return heading;
}

std::vector<double> unwrapped_headings(const std::vector<double>& x, const std::vector<double>& y) {
  const int steps = static_cast<int>(x.size()) - 1;
  std::vector<double> heading(steps > 0 ? steps : 0);
  for (int k = 0; k < steps; ++k) {
    const double raw = std::atan2(y[k + 1] - y[k], x[k + 1] - x[k]);
    heading[k] = k == 0 ? raw : raw + 2 * pi * std::round((heading[k - 1] - raw) / (2 * pi));
  }
  return heading;
}

Reference reference_from_positions(const std::vector<double>& x, const std::vector<double>& y,
                                   const RobotParams& robot, double sample_time, int samples) {
  return reference_from_headings(x, y, step_headings(x, y), robot, sample_time, samples);
}

Reference reference_from_headings(const std::vector<double>& x, const std::vector<double>& y,
                                  const std::vector<double>& heading, const RobotParams& robot,
                                  double sample_time, int samples) {
  if (samples < 0 || static_cast<int>(x.size()) < samples + 2 || y.size() != x.size() ||
      static_cast<int>(heading.size()) < samples + 1) {
    throw std::invalid_argument("a reference of N samples needs N + 2 positions and N + 1 headings");
  }
  Reference ref;
  ref.x.assign(x.begin(), x.begin() + samples);
  ref.y.assign(y.begin(), y.begin() + samples);
  ref.theta.assign(heading.begin(), heading.begin() + samples);
  ref.v.resize(samples);
  ref.omega.resize(samples);
  ref.wheel_right.resize(samples);
  ref.wheel_left.resize(samples);
  const double half_track = robot.track_width / 2;
  for (int k = 0; k < samples; ++k) {
    ref.v[k] = std::hypot(x[k + 1] - x[k], y[k + 1] - y[k]) / sample_time;
    ref.omega[k] = (heading[k + 1] - heading[k]) / sample_time;
    ref.wheel_right[k] = (ref.v[k] + ref.omega[k] * half_track) / robot.wheel_radius;
    ref.wheel_left[k] = (ref.v[k] - ref.omega[k] * half_track) / robot.wheel_radius;
  }
  return ref;
}

}  // namespace cdnc
