#include "cdnc/reference/feasibility.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace cdnc {
namespace {

//! Four significant digits: a warning is read by a person, not parsed.
std::string brief(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

}  // namespace

std::vector<Warning> feasibility_warnings(const Reference& ref, const RobotParams& robot, double sample_time,
                                          int samples) {
  std::vector<Warning> warnings;
  int wheel_at = -1;
  bool right = true;
  double wheel = robot.max_wheel_speed;  // the largest |ω_rr|, |ω_rl| above the limit
  int turn_at = -1;
  double turn = std::numbers::pi / 2;  // the largest |θ_r(k+1) − θ_r(k)| above π/2
  for (int k = 0; k < std::min(samples, ref.size()); ++k) {
    if (std::abs(ref.wheel_right[k]) > wheel) {
      wheel = std::abs(ref.wheel_right[k]);
      wheel_at = k;
      right = true;
    }
    if (std::abs(ref.wheel_left[k]) > wheel) {
      wheel = std::abs(ref.wheel_left[k]);
      wheel_at = k;
      right = false;
    }
    if (std::abs(ref.omega[k]) * sample_time > turn) {
      turn = std::abs(ref.omega[k]) * sample_time;
      turn_at = k;
    }
  }
  if (wheel_at >= 0) {
    const double value = right ? ref.wheel_right[wheel_at] : ref.wheel_left[wheel_at];
    warnings.push_back({"trajectory", "the reference needs " + brief(value) + " rad/s on the " +
                                          (right ? "right" : "left") + " wheel at t = " +
                                          brief(wheel_at * sample_time) + " s; robot.max_wheel_speed is " +
                                          brief(robot.max_wheel_speed)});
  }
  if (turn_at >= 0) {
    warnings.push_back({"trajectory", "the reference turns by " + brief(turn) + " rad between t = " +
                                          brief(turn_at * sample_time) + " s and t = " +
                                          brief((turn_at + 1) * sample_time) +
                                          " s, more than pi/2 in one sample: the path is too tight for "
                                          "sample_time " + brief(sample_time) + " s"});
  }
  return warnings;
}

}  // namespace cdnc
