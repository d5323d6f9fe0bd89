// The waypoint reference of docs/spec/PATHS.md against values worked by hand.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/reference/reference.hpp"
#include "cdnc/reference/reference_steps.hpp"
#include "cdnc/reference/waypoints.hpp"

using namespace cdnc;
using doctest::Approx;
using std::numbers::pi;

namespace {

WaypointPath path_of(std::vector<std::array<double, 2>> points) {
  WaypointPath path;
  path.points = std::move(points);
  return path;
}

WaypointPath path_of(std::vector<std::array<double, 2>> points, std::vector<double> times) {
  WaypointPath path = path_of(std::move(points));
  path.times = std::move(times);
  return path;
}

}  // namespace

TEST_CASE("a two-point path is the straight segment, cubic or linear, and rests at its end") {
  for (const Interpolation interpolation : {Interpolation::cubic, Interpolation::linear}) {
    CAPTURE(to_string(interpolation));
    WaypointPath path = path_of({{0, 0}, {2, 1}});
    path.speed = 0.5;  // |P1 − P0| = √5 m → t_1 = 2√5 s
    path.interpolation = interpolation;
    const WaypointSpline spline(path);
    REQUIRE(spline.knots().size() == 2);
    CHECK(spline.end_time() == Approx(2 * std::sqrt(5.0)));
    const double t = std::sqrt(5.0);  // halfway
    CHECK(spline.position(t)[0] == Approx(1.0));
    CHECK(spline.position(t)[1] == Approx(0.5));
    CHECK(spline.velocity(0.3)[0] == Approx(2 / std::sqrt(5.0) * 0.5));
    CHECK(spline.acceleration(0.3)[0] == Approx(0.0));
    // Past the end: exactly the last point, at rest.
    CHECK(spline.position(100)[0] == 2.0);
    CHECK(spline.position(100)[1] == 1.0);
    CHECK(spline.velocity(100)[0] == 0.0);
  }
}

TEST_CASE("the natural spline through three points: worked by hand, zero curvature at both ends") {
  // y: 0, 1, 0 at t = 0, 1, 2. Interior row M0 + 4 M1 + M2 = 6 (−1 − 1) → M1 = −3; segment 0 is
  // y = 1.5 s − 0.5 s³, segment 1 is 1 − 1.5 s² + 0.5 s³.
  const WaypointSpline spline(path_of({{0, 0}, {1, 1}, {2, 0}}, {0, 1, 2}));
  CHECK(spline.position(0.5)[1] == Approx(1.5 * 0.5 - 0.5 * 0.125));
  CHECK(spline.position(1.5)[1] == Approx(1 - 1.5 * 0.25 + 0.5 * 0.125));
  CHECK(spline.position(1.0)[1] == Approx(1.0));
  CHECK(spline.position(0.5)[0] == Approx(0.5));  // x = t exactly: M = 0 on a straight line
  CHECK(spline.acceleration(0)[1] == Approx(0.0));
  CHECK(spline.acceleration(2)[1] == Approx(0.0));  // the last knot belongs to the last segment
  CHECK(spline.acceleration(1)[1] == Approx(-3.0));
  CHECK(spline.velocity(0)[1] == Approx(1.5));
  CHECK(spline.velocity(1)[1] == Approx(0.0).epsilon(1e-12));
  CHECK(spline.velocity(1 - 1e-9)[1] == Approx(0.0).scale(1).epsilon(1e-8));
}

TEST_CASE("the periodic spline through a diamond: worked by hand, and its seam is smooth") {
  // x: 1, 0, −1, 0, 1 at t = 0 … 4. Rows M_{i−1} + 4 M_i + M_{i+1} = 6 ΔΔX_i give
  // M = (−3, 0, 3, 0); segment 0 is x = 1 − 1.5 s² + 0.5 s³.
  WaypointPath path = path_of({{1, 0}, {0, 1}, {-1, 0}, {0, -1}}, {0, 1, 2, 3, 4});
  path.closed = true;
  const WaypointSpline spline(path);
  CHECK(spline.end_time() == 4.0);
  CHECK(spline.position(0.5)[0] == Approx(1 - 1.5 * 0.25 + 0.5 * 0.125));
  CHECK(spline.acceleration(0)[0] == Approx(-3.0));
  CHECK(spline.acceleration(2)[0] == Approx(3.0));
  CHECK(spline.velocity(0)[0] == Approx(0.0).scale(1));
  // Laps: t mod T.
  CHECK(spline.position(4.5)[0] == Approx(spline.position(0.5)[0]));
  CHECK(spline.position(8)[0] == 1.0);
  CHECK(spline.position(8)[1] == 0.0);

  SUBCASE("uneven knots: value, first and second derivative meet across t_m = t_0") {
    WaypointPath uneven = path_of({{0, 0}, {2, 0.5}, {3, 2}, {1, 3}, {-1, 1}}, {0, 1, 3, 3.5, 5, 7});
    uneven.closed = true;
    const WaypointSpline s(uneven);
    const double T = 7, eps = 1e-7;
    for (int axis = 0; axis < 2; ++axis) {
      CAPTURE(axis);
      CHECK(s.position(T - eps)[axis] == Approx(s.position(0)[axis]).scale(1).epsilon(1e-5));
      CHECK(s.velocity(T - eps)[axis] == Approx(s.velocity(0)[axis]).scale(1).epsilon(1e-5));
      CHECK(s.acceleration(T - eps)[axis] == Approx(s.acceleration(0)[axis]).scale(1).epsilon(1e-5));
      // and across an interior knot
      CHECK(s.velocity(3 - eps)[axis] == Approx(s.velocity(3)[axis]).scale(1).epsilon(1e-5));
      CHECK(s.acceleration(3 - eps)[axis] == Approx(s.acceleration(3)[axis]).scale(1).epsilon(1e-5));
    }
  }
}

TEST_CASE("a linear closed path runs back to its first point and laps") {
  WaypointPath path = path_of({{0, 0}, {1, 0}, {1, 1}});
  path.closed = true;
  path.speed = 1;
  path.interpolation = Interpolation::linear;
  const WaypointSpline spline(path);
  CHECK(spline.end_time() == Approx(2 + std::sqrt(2.0)));
  const double back = 2 + std::sqrt(2.0) / 2;  // halfway down the diagonal
  CHECK(spline.position(back)[0] == Approx(0.5));
  CHECK(spline.position(back)[1] == Approx(0.5));
  CHECK(spline.position(spline.end_time() + 1.5)[0] == Approx(1.0));
  CHECK(spline.position(spline.end_time() + 1.5)[1] == Approx(0.5));
}

TEST_CASE("the knot rule: chord length over speed, one more knot back to P0 when closed") {
  WaypointPath path = path_of({{0, 0}, {3, 4}, {3, 5}});
  path.speed = 0.5;
  const std::vector<double> open = waypoint_knots(path);
  REQUIRE(open.size() == 3);
  CHECK(open[0] == 0.0);
  CHECK(open[1] == Approx(10.0));
  CHECK(open[2] == Approx(12.0));
  CHECK(waypoint_duration(path) == Approx(12.0));
  path.closed = true;
  const std::vector<double> closed = waypoint_knots(path);
  REQUIRE(closed.size() == 4);
  CHECK(closed[3] == Approx(12 + 2 * std::sqrt(34.0)));
  CHECK(waypoint_duration(path) == Approx(12 + 2 * std::sqrt(34.0)));
  // Given times win over speed.
  path.times = {0, 1, 2, 5};
  CHECK(waypoint_knots(path) == *path.times);
  CHECK(waypoint_duration(path) == 5.0);
  path.times = std::vector<double>{};  // invalid, but the default duration is asked for first
  CHECK(waypoint_duration(path) == 0.0);
}

TEST_CASE("a time exactly at a knot belongs to the segment that starts there") {
  WaypointPath path = path_of({{0, 0}, {1, 0}, {1, 1}}, {0, 1, 2});
  path.interpolation = Interpolation::linear;
  const WaypointSpline spline(path);
  CHECK(spline.velocity(1)[0] == 0.0);  // segment 1 goes up
  CHECK(spline.velocity(1)[1] == 1.0);
  CHECK(spline.velocity(2)[1] == 1.0);  // the last knot: the last segment
}

TEST_CASE("the zero-step heading rule") {
  SUBCASE("a path that starts at rest faces its first step") {
    const std::vector<double> h = step_headings({0, 0, 0, 1, 1, 1}, {0, 0, 0, 1, 1, 1});
    REQUIRE(h.size() == 5);
    for (const double theta : h) CHECK(theta == Approx(pi / 4));
  }
  SUBCASE("a step of at most 1e-12 m keeps the heading; a turn is unwrapped") {
    const std::vector<double> h = step_headings({0, 1, 1 + 1e-13, 1, 1}, {0, 0, 0, -1, -1});
    REQUIRE(h.size() == 4);
    CHECK(h[0] == 0.0);
    CHECK(h[1] == 0.0);
    CHECK(h[2] == Approx(-pi / 2));
    CHECK(h[3] == Approx(-pi / 2));
  }
  SUBCASE("no step at all: heading 0") {
    CHECK(step_headings({2, 2, 2}, {1, 1, 1}) == std::vector<double>{0, 0});
  }
}

TEST_CASE("the held end: past t_end an open path's reference rests, heading kept, v = omega = 0") {
  WaypointPath path = path_of({{0, 0}, {1, 0}, {1, 1}}, {0, 1, 2});
  path.interpolation = Interpolation::linear;
  const WaypointSpline spline(path);
  std::vector<double> x, y;
  const int samples = 10;  // t = 0 … 4.5 s at 0.5 s; the path ends at 2 s
  spline.sample(0.5, samples + 2, x, y);
  const Reference ref = reference_from_positions(x, y, RobotParams{}, 0.5, samples);
  REQUIRE(ref.size() == samples);
  CHECK(ref.x[9] == 1.0);
  CHECK(ref.y[9] == 1.0);
  CHECK(ref.theta[3] == Approx(pi / 2));  // 1.5 s → 2 s: up the last segment
  for (int k = 4; k < samples; ++k) {
    CAPTURE(k);
    CHECK(ref.theta[k] == ref.theta[3]);
    CHECK(ref.v[k] == 0.0);
    CHECK(ref.omega[k] == 0.0);
    CHECK(ref.wheel_right[k] == 0.0);
    CHECK(ref.wheel_left[k] == 0.0);
  }
  CHECK(ref.v[3] == Approx(1.0));
  CHECK(ref.omega[1] == Approx((pi / 2) / 0.5));  // 0.5→1 s along x, 1→1.5 s up: a quarter turn
}

TEST_CASE("reference_from_positions gives make_reference's bits for the built-in kinds") {
  for (const TrajectoryKind kind : {TrajectoryKind::paper, TrajectoryKind::circle, TrajectoryKind::figure_eight}) {
    CAPTURE(to_string(kind));
    TrajectoryParams trajectory;
    trajectory.kind = kind;
    const int samples = 300;
    const Reference direct = make_reference(trajectory, RobotParams{}, 0.4, samples);
    std::vector<double> x(samples + 2), y(samples + 2);
    for (int k = 0; k < samples + 2; ++k) {
      const ReferencePoint p = reference_position(trajectory, k * 0.4);
      x[k] = p.x;
      y[k] = p.y;
    }
    const Reference steps = reference_from_positions(x, y, RobotParams{}, 0.4, samples);
    CHECK(steps.theta == direct.theta);
    CHECK(steps.v == direct.v);
    CHECK(steps.omega == direct.omega);
    CHECK(steps.wheel_right == direct.wheel_right);
    CHECK(steps.wheel_left == direct.wheel_left);
  }
  CHECK_THROWS_AS(reference_from_positions({0, 1}, {0, 1}, RobotParams{}, 0.4, 1), std::invalid_argument);
}

TEST_CASE("validation names the field, the index, the value and the rule") {
  const auto fails = [](const WaypointPath& path, const std::string& field, const std::string& message) {
    CAPTURE(field);
    try {
      validate_waypoints(path);
      FAIL("accepted");
    } catch (const ConfigError& e) {
      CHECK(e.field() == field);
      CHECK(std::string(e.what()) == message);
    }
  };
  fails(path_of({{0, 0}}), "trajectory.points", "trajectory.points must have 2 to 10000 points, got 1");
  WaypointPath two = path_of({{0, 0}, {1, 0}});
  two.closed = true;
  fails(two, "trajectory.points", "trajectory.points must have 3 to 10000 points with trajectory.closed, got 2");
  fails(path_of({{0, 0}, {1, 0}, {2, 0}, {3, NAN}}), "trajectory.points[3]",
        "trajectory.points[3] must be finite with |x| and |y| at most 1000000, got [3, nan]");
  fails(path_of({{0, 0}, {2e6, 0}}), "trajectory.points[1]",
        "trajectory.points[1] must be finite with |x| and |y| at most 1000000, got [2000000, 0]");
  fails(path_of({{0, 0}, {1, 0}, {1, 0}}), "trajectory.points[2]",
        "trajectory.points[2] must be at least 1e-9 m from trajectory.points[1], got 0 m");
  WaypointPath loop = path_of({{0, 0}, {1, 0}, {1, 1}, {0, 0}});
  loop.closed = true;
  fails(loop, "trajectory.points[3]",
        "trajectory.points[3] must be at least 1e-9 m from trajectory.points[0] (a closed path returns to its "
        "first point by itself), got 0 m");
  WaypointPath slow = path_of({{0, 0}, {1, 0}});
  slow.speed = 0;
  fails(slow, "trajectory.speed", "trajectory.speed must be greater than 0 and at most 1000, got 0");
  slow.speed = 1001;
  fails(slow, "trajectory.speed", "trajectory.speed must be greater than 0 and at most 1000, got 1001");

  const std::vector<std::array<double, 2>> three = {{0, 0}, {1, 0}, {1, 1}};
  fails(path_of(three, std::vector<double>{0, 1}), "trajectory.times",
        "trajectory.times must have 3 values (one per point), got 2");
  fails(path_of(three, std::vector<double>{}), "trajectory.times",
        "trajectory.times must have 3 values (one per point), got 0");  // given empty is not left out
  WaypointPath closed = path_of(three, {0, 1, 2});
  closed.closed = true;
  fails(closed, "trajectory.times",
        "trajectory.times must have 4 values (one per point, then the period), got 3");
  fails(path_of(three, {0.5, 1, 2}), "trajectory.times[0]", "trajectory.times[0] must be 0, got 0.5");
  fails(path_of(three, {0, 3, 2}), "trajectory.times[2]",
        "trajectory.times[2] must be greater than trajectory.times[1] (3), got 2");
  fails(path_of(three, {0, 1, 1}), "trajectory.times[2]",
        "trajectory.times[2] must be greater than trajectory.times[1] (1), got 1");
  fails(path_of(three, {0, INFINITY, 2}), "trajectory.times[1]", "trajectory.times[1] must be a finite number, got inf");
  fails(path_of(three, {0, 1, 2e6}), "trajectory.times[2]", "trajectory.times[2] must be at most 1000000, got 2000000");

  // The spline validates before it builds.
  CHECK_THROWS_WITH_AS(WaypointSpline(path_of({{0, 0}})), doctest::Contains("trajectory.points"), ConfigError);
  std::vector<std::array<double, 2>> many(kMaxWaypoints + 1);
  for (int i = 0; i < kMaxWaypoints + 1; ++i) many[i] = {double(i), 0};
  fails(path_of(many), "trajectory.points", "trajectory.points must have 2 to 10000 points, got 10001");
  many.pop_back();
  CHECK_NOTHROW(validate_waypoints(path_of(many)));
}

TEST_CASE("the CSV form: x,y or t,x,y, column names, comments and blank lines") {
  const WaypointCsv plain = parse_waypoint_csv("# a lane change\nx,y\n0,0\n\n 1.5 , -2e-1\r\n+3,1\n");
  REQUIRE(plain.points.size() == 3);
  CHECK(plain.times.empty());
  CHECK(plain.points[1] == std::array<double, 2>{1.5, -0.2});
  CHECK(plain.points[2] == std::array<double, 2>{3, 1});
  CHECK(plain.lines == std::vector<int>{3, 5, 6});

  const WaypointCsv timed = parse_waypoint_csv("T,X,Y\n0,0,0\n2,1,0\n5,1,1");  // no final newline
  CHECK(timed.times == std::vector<double>{0, 2, 5});
  CHECK(timed.points[2] == std::array<double, 2>{1, 1});

  const WaypointCsv bare = parse_waypoint_csv("0,0\n1,1\n");
  CHECK(bare.points.size() == 2);
  CHECK(parse_waypoint_csv("").points.empty());
}

TEST_CASE("a bad CSV line is an error that names it") {
  const auto fails = [](const char* text, int line, const std::string& message) {
    CAPTURE(text);
    try {
      parse_waypoint_csv(text);
      FAIL("accepted");
    } catch (const CsvError& e) {
      CHECK(e.line() == line);
      CHECK(std::string(e.what()) == message);
    }
  };
  fails("x,y\n0,0\n1,1\n# c\n\n2,2\n1.0,abc\n", 7, "line 7: expected 2 or 3 numbers, got \"1.0,abc\"");
  fails("0,0\n1\n", 2, "line 2: expected 2 or 3 numbers, got \"1\"");
  fails("0,0\n1,2,3,4\n", 2, "line 2: expected 2 or 3 numbers, got \"1,2,3,4\"");
  fails("0,0\n1,nan\n", 2, "line 2: expected 2 or 3 numbers, got \"1,nan\"");
  fails("0,0\n1,\n", 2, "line 2: expected 2 or 3 numbers, got \"1,\"");
  fails("0,0\n0,1,1\n", 2, "line 2: expected 2 numbers, as on line 1, got \"0,1,1\"");
  fails("t,x,y\n0,0,0\n1,1\n", 3, "line 3: expected 3 numbers, as on line 1, got \"1,1\"");
  fails("0,0\nx,y\n", 2, "line 2: expected 2 or 3 numbers, got \"x,y\"");  // names come first

  // A closed path with times ends back at its first point, at the period.
  WaypointPath loop = waypoint_path_from_csv("t,x,y\n0,0,0\n1,1,0\n2,1,1\n4,0,0\n", true);
  CHECK(loop.points.size() == 3);
  CHECK(loop.times == std::vector<double>{0, 1, 2, 4});
  CHECK_FALSE(waypoint_path_from_csv("0,0\n1,0\n", false).times.has_value());
  CHECK_NOTHROW(validate_waypoints(loop));
  try {
    waypoint_path_from_csv("t,x,y\n0,0,0\n1,1,0\n2,1,1\n", true);
    FAIL("accepted");
  } catch (const CsvError& e) {
    CHECK(e.line() == 4);
    CHECK(std::string(e.what()) == "line 4: a closed path with times must end with a line back at its first point, "
                                   "whose time is the period");
  }
  // Without times a repeated first point closes the loop by itself.
  WaypointPath square = waypoint_path_from_csv("0,0\n1,0\n1,1\n0,0\n", true, Interpolation::linear, 2.0);
  CHECK(square.points.size() == 3);
  CHECK(square.speed == 2.0);
  CHECK(square.interpolation == Interpolation::linear);
  CHECK_NOTHROW(validate_waypoints(square));
  // Open, the repeat stays: an out-and-back route.
  CHECK(waypoint_path_from_csv("0,0\n1,0\n0,0\n", false).points.size() == 3);
}
