// Feasibility warnings of docs/spec/PATHS.md: data, with the largest value and its time.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "cdnc/reference/feasibility.hpp"
#include "cdnc/reference/reference.hpp"
#include "cdnc/reference/reference_steps.hpp"
#include "cdnc/reference/waypoints.hpp"

using namespace cdnc;

namespace {

Reference waypoint_reference(const WaypointPath& path, double sample_time, int samples) {
  const WaypointSpline spline(path);
  std::vector<double> x, y;
  spline.sample(sample_time, samples + 2, x, y);
  return reference_from_positions(x, y, RobotParams{}, sample_time, samples);
}

}  // namespace

TEST_CASE("the built-in kinds at their defaults warn of nothing") {
  for (const TrajectoryKind kind : {TrajectoryKind::paper, TrajectoryKind::circle, TrajectoryKind::figure_eight}) {
    CAPTURE(to_string(kind));
    TrajectoryParams trajectory;
    trajectory.kind = kind;
    const Reference ref = make_reference(trajectory, RobotParams{}, 0.4, 300);
    CHECK(feasibility_warnings(ref, RobotParams{}, 0.4, ref.size()).empty());
  }
}

TEST_CASE("a path too fast for the wheels names the largest wheel speed and its time") {
  // Linear: 0.5 m/s, then one sample (2 → 2.4 s) at 5 m/s = 66.67 rad/s on both wheels, then
  // 0.28 m/s.
  WaypointPath path;
  path.points = {{0, 0}, {1, 0}, {3, 0}, {4, 0}};
  path.times = {0, 2, 2.4, 6};
  path.interpolation = Interpolation::linear;
  const Reference ref = waypoint_reference(path, 0.4, 12);
  const std::vector<Warning> warnings = feasibility_warnings(ref, RobotParams{}, 0.4, ref.size());
  // Only the run's samples count: the fast sample (k = 5) lies past a 5-sample run.
  CHECK(feasibility_warnings(ref, RobotParams{}, 0.4, 5).empty());
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].field == "trajectory");
  CHECK(warnings[0].message ==
        "the reference needs 66.67 rad/s on the right wheel at t = 2 s; robot.max_wheel_speed is 13.33");
}

TEST_CASE("a corner sharper than pi/2 in one sample warns that the path is too coarse") {
  // Linear, 1 m/s, Ts = 1 s: (0,0) → (1,0) → halfway down the diagonal back: a turn of 3π/4.
  WaypointPath path;
  path.points = {{0, 0}, {1, 0}, {0, 1}};
  path.speed = 1;
  path.interpolation = Interpolation::linear;
  RobotParams robot;
  robot.max_wheel_speed = 1e4;  // only the turn
  const WaypointSpline spline(path);
  std::vector<double> x, y;
  spline.sample(1.0, 5, x, y);
  const Reference ref = reference_from_positions(x, y, robot, 1.0, 3);
  const std::vector<Warning> warnings = feasibility_warnings(ref, robot, 1.0, ref.size());
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].field == "trajectory");
  CHECK(warnings[0].message ==
        "the reference turns by 2.356 rad between t = 0 s and t = 1 s, more than pi/2 in one sample: the path "
        "is too tight for sample_time 1 s");
  // Both at once, in the documented order.
  const std::vector<Warning> both = feasibility_warnings(ref, RobotParams{}, 1.0, ref.size());
  REQUIRE(both.size() == 2);
  CHECK(both[0].message.find("right wheel") != std::string::npos);
  CHECK(both[1].message.find("turns by") != std::string::npos);
}
