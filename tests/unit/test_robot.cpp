#include <doctest/doctest.h>

#include <cmath>

#include "cdnc/plant/prediction.hpp"
#include "cdnc/plant/robot.hpp"

using namespace cdnc;

namespace {
std::vector<double> calm(int samples, int substeps = 10) {
  return disturbance_table(Disturbance{0.0, 0.0}, 0.4, substeps, samples);
}
}  // namespace

TEST_CASE("equal torques drive straight, accelerating as eq. 7 says") {
  const RobotParams robot;
  RobotState s = initial_state(Pose{});
  Heading heading = Heading::of(s.theta);
  advance_sample(robot, s, heading, {0.5, 0.5}, 0.4, 10, calm(1), 0);
  const double a = 1.0 / (robot.mass * robot.wheel_radius);  // (τr + τl) / (m r)
  CHECK(s.theta == 0.0);
  CHECK(s.omega == 0.0);
  CHECK(s.y == 0.0);
  CHECK(s.v == doctest::Approx(a * 0.4).epsilon(1e-14));
  CHECK(s.x == doctest::Approx(0.2 + a * 0.4 * 0.4 / 2).epsilon(1e-14));  // RK4 is exact here
}

TEST_CASE("opposite torques turn on the spot") {
  const RobotParams robot;
  RobotState s = initial_state(Pose{});
  Heading heading = Heading::of(s.theta);
  advance_sample(robot, s, heading, {0.1, -0.1}, 0.4, 10, calm(1), 0);
  const double alpha = robot.track_width * 0.2 / (2 * robot.wheel_radius * robot.inertia);
  CHECK(s.v == doctest::Approx(0.0));
  CHECK(s.x == doctest::Approx(0.2));
  CHECK(s.omega == doctest::Approx(alpha * 0.4).epsilon(1e-14));
  CHECK(s.theta == doctest::Approx(alpha * 0.4 * 0.4 / 2).epsilon(1e-14));
}

TEST_CASE("the wheel-speed clamp holds under full torque") {
  RobotParams robot;
  robot.max_wheel_speed = 5;
  const auto d = calm(40);
  RobotState s = initial_state(Pose{});
  Heading heading = Heading::of(s.theta);
  for (int k = 0; k < 40; ++k) {
    advance_sample(robot, s, heading, {3.0, k < 20 ? 3.0 : -3.0}, 0.4, 10, d, k);
    const WheelSpeeds w = wheel_speeds(robot, s);
    CAPTURE(k);
    CHECK(std::abs(w.right) <= 5 + 1e-12);
    CHECK(std::abs(w.left) <= 5 + 1e-12);
  }
  CHECK(s.v == doctest::Approx(0.0).epsilon(1e-12));  // right at +5, left at -5: spinning
  CHECK(std::abs(s.omega) == doctest::Approx(robot.wheel_radius * 10 / robot.track_width));
}

TEST_CASE("the disturbance moves a robot at rest") {
  const RobotParams robot;
  const Disturbance d{0.01, 2.0};
  RobotState s = initial_state(Pose{});
  Heading heading = Heading::of(s.theta);
  advance_sample(robot, s, heading, {}, 0.4, 10, disturbance_table(d, 0.4, 10, 1), 0);
  // θ̇ = d(t): θ(0.4) = ∫ 0.01 sin 2t dt = 0.005 (1 − cos 0.8)
  CHECK(s.theta == doctest::Approx(0.005 * (1 - std::cos(0.8))).epsilon(1e-9));
  CHECK(s.v == 0.0);
  CHECK(s.x > 0.2);
}

TEST_CASE("the prediction model agrees with the plant without disturbance") {
  const RobotParams robot;
  const auto d = calm(6);
  RobotState plant{0.2, 0.1, 0.3, 0.2, 0.5};
  Heading plant_heading = Heading::of(plant.theta);
  RobotState model = plant;
  Heading heading = Heading::of(model.theta);
  const PredictionModel prediction(robot, 0.4, 10);
  const Torques torques[] = {{1.0, -0.5}, {3, 3}, {-3, 3}, {0.2, 0.1}, {3, -3}, {-0.7, -2}};
  for (int k = 0; k < 6; ++k) {
    advance_sample(robot, plant, plant_heading, torques[k], 0.4, 10, d, k);
    prediction.advance(model, heading, torques[k]);
    CAPTURE(k);
    CHECK(heading.cos == doctest::Approx(std::cos(model.theta)).epsilon(1e-12));
    CHECK(model.x == doctest::Approx(plant.x).epsilon(1e-12));
    CHECK(model.y == doctest::Approx(plant.y).epsilon(1e-12));
    CHECK(model.theta == doctest::Approx(plant.theta).epsilon(1e-12));
    CHECK(model.v == doctest::Approx(plant.v).epsilon(1e-12));
    CHECK(model.omega == doctest::Approx(plant.omega).epsilon(1e-12));
  }
}

TEST_CASE("the prediction model also holds for long substeps") {
  const RobotParams robot;
  const auto d = calm(3, 1);
  RobotState plant{0, 0, 1.0, 0.5, 2.0};
  Heading plant_heading = Heading::of(plant.theta);
  RobotState model = plant;
  Heading heading = Heading::of(model.theta);
  advance_sample(robot, plant, plant_heading, {0.3, -0.2}, 0.4, 1, d, 0);  // δ = 0.8 rad: library sin/cos path
  PredictionModel(robot, 0.4, 1).advance(model, heading, {0.3, -0.2});
  CHECK(model.x == doctest::Approx(plant.x).epsilon(1e-12));
  CHECK(model.y == doctest::Approx(plant.y).epsilon(1e-12));
}
