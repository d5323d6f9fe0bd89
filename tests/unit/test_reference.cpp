#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "cdnc/reference/reference.hpp"

using namespace cdnc;
using std::numbers::pi;

TEST_CASE("paper path starts heading clockwise at theta_r(0) = -1.4726 rad") {
  const Reference ref = make_reference(TrajectoryParams{}, RobotParams{}, 0.4, 300);
  REQUIRE(ref.size() == 300);
  CHECK(ref.x[0] == doctest::Approx(0.5));
  CHECK(ref.y[0] == doctest::Approx(0.0));
  CHECK(ref.theta[0] == doctest::Approx(-1.4726).epsilon(1e-4));
  // eqs. 24-25 at t = 0.4 s, by hand
  const double x1 = 1.5 * std::cos(pi * 0.4 / 60) - std::cos(5 * pi * 0.4 / 60);
  const double y1 = 1.5 * std::sin(pi * 0.4 / 60) - std::sin(4 * pi * 0.4 / 60);
  CHECK(ref.x[1] == doctest::Approx(x1).epsilon(1e-15));
  CHECK(ref.theta[0] == doctest::Approx(std::atan2(y1, x1 - 0.5)).epsilon(1e-15));
  CHECK(ref.v[0] == doctest::Approx(std::hypot(x1 - 0.5, y1) / 0.4).epsilon(1e-15));
}

TEST_CASE("reference heading is unwrapped: no step larger than pi") {
  TrajectoryParams circle;
  circle.kind = TrajectoryKind::circle;
  circle.period = 10;  // several turns in 60 samples
  const Reference ref = make_reference(circle, RobotParams{}, 0.4, 60);
  for (int k = 1; k < ref.size(); ++k) {
    CAPTURE(k);
    CHECK(std::abs(ref.theta[k] - ref.theta[k - 1]) <= pi);
  }
  CHECK(ref.theta.back() - ref.theta.front() > 4 * pi);  // kept turning, never jumped back
}

TEST_CASE("circle reference: constant speed, turn rate and wheel speeds") {
  TrajectoryParams circle;
  circle.kind = TrajectoryKind::circle;
  circle.radius = 2;
  circle.period = 40;
  const RobotParams robot;
  const Reference ref = make_reference(circle, robot, 0.4, 50);
  const double dphi = 2 * pi * 0.4 / 40;
  const double chord = 2 * 2 * std::sin(dphi / 2) / 0.4;
  for (int k = 0; k < ref.size(); ++k) {
    CAPTURE(k);
    CHECK(std::hypot(ref.x[k], ref.y[k]) == doctest::Approx(2.0));
    CHECK(ref.v[k] == doctest::Approx(chord));
    CHECK(ref.omega[k] == doctest::Approx(dphi / 0.4));
    CHECK(ref.wheel_right[k] == doctest::Approx((ref.v[k] + ref.omega[k] * robot.track_width / 2) / robot.wheel_radius));
    CHECK(ref.wheel_left[k] == doctest::Approx((ref.v[k] - ref.omega[k] * robot.track_width / 2) / robot.wheel_radius));
  }
}

TEST_CASE("figure eight passes through the origin twice a period") {
  TrajectoryParams eight;
  eight.kind = TrajectoryKind::figure_eight;
  eight.amplitude = 1.5;
  eight.period = 20;
  const ReferencePoint half = reference_position(eight, 10);
  CHECK(half.x == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(half.y == doctest::Approx(0.0).epsilon(1e-12));
  const ReferencePoint quarter = reference_position(eight, 5);
  CHECK(quarter.x == doctest::Approx(1.5));
}

TEST_CASE("reference past the run's end follows the same formula") {
  const Reference shorter = make_reference(TrajectoryParams{}, RobotParams{}, 0.4, 300);
  const Reference longer = make_reference(TrajectoryParams{}, RobotParams{}, 0.4, 320);
  for (int k = 0; k < 300; ++k) {
    CAPTURE(k);
    CHECK(longer.theta[k] == shorter.theta[k]);
    CHECK(longer.wheel_right[k] == shorter.wheel_right[k]);
  }
}

TEST_CASE("wrap_angle maps into the interval from -pi (open) to pi (closed)") {
  CHECK(wrap_angle(pi) == doctest::Approx(pi));
  CHECK(wrap_angle(-pi) == doctest::Approx(pi));
  CHECK(wrap_angle(3 * pi / 2) == doctest::Approx(-pi / 2));
  CHECK(wrap_angle(-7.0) == doctest::Approx(-7.0 + 2 * pi));
  CHECK(wrap_angle(0.3) == doctest::Approx(0.3));
}
