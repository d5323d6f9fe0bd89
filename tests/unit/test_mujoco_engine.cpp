// Engine mujoco (docs/spec/PLANT.md): MuJoCo 2.2.2 driven open loop against MODEL.md's plant.

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "cdnc/plant/robot.hpp"
#include "plant/mujoco_engine.hpp"
#include "same_bits.hpp"

using namespace cdnc;
using cdnc::testing::same_bits;

namespace {

constexpr double kSampleTime = 0.1;  // the model's samples, each of kSubsteps RK4 steps of 1 ms
constexpr int kSubsteps = 100;

MujocoParams settings(double friction, MujocoIntegrator integrator = MujocoIntegrator::euler,
                      double timestep = 0.001) {
  MujocoParams s;
  s.friction = friction;
  s.integrator = integrator;
  s.timestep = timestep;
  s.wheel_mass = 0.05;
  return s;
}

//! The largest distance between MuJoCo's and MODEL.md's positions at the samples of a 10 s
//! open-loop run with constant torques, and both final states.
struct OpenLoop {
  double max_distance = 0;
  RobotState engine, model;
};

OpenLoop open_loop(const MujocoParams& s, Torques torques, const Pose& pose = Pose{}, double duration = 10) {
  const RobotParams robot;
  MujocoEngine engine(robot, s, pose);
  const int samples = static_cast<int>(std::lround(duration / kSampleTime));
  const std::vector<double> calm = disturbance_table(Disturbance{0.0, 0.0}, kSampleTime, kSubsteps, samples);
  RobotState model = initial_state(pose);
  Heading heading = Heading::of(model.theta);
  const int steps_per_sample = static_cast<int>(std::lround(kSampleTime / s.timestep));
  OpenLoop result;
  for (int k = 0; k < samples; ++k) {
    for (int i = 0; i < steps_per_sample; ++i) engine.step(torques);
    advance_sample(robot, model, heading, torques, kSampleTime, kSubsteps, calm, k);
    const RobotState e = engine.state();
    result.max_distance = std::max(result.max_distance, std::hypot(e.x - model.x, e.y - model.y));
  }
  result.engine = engine.state();
  result.model = model;
  return result;
}

}  // namespace

TEST_CASE("the robot starts at rest at its pose and stays there without torque") {
  const Pose pose{0.5, -0.25, 7.0};  // a heading beyond 2π stays as given
  MujocoEngine engine(RobotParams{}, settings(1.0), pose);
  const RobotState s = engine.state();
  CHECK(s.x == 0.5);
  CHECK(s.y == -0.25);
  CHECK(s.theta == 7.0);
  CHECK(s.v == 0.0);
  CHECK(s.omega == 0.0);
  CHECK(engine.time() == 0.0);
  for (int i = 0; i < 1000; ++i) engine.step({0, 0});
  const RobotState rest = engine.state();
  CHECK(engine.time() == doctest::Approx(1.0).epsilon(1e-12));
  // Settling onto the soft floor moves it by a hair, no more.
  CHECK(std::hypot(rest.x - 0.5, rest.y + 0.25) < 1e-4);
  CHECK(std::abs(rest.theta - 7.0) < 1e-4);
  CHECK(std::abs(rest.v) < 1e-3);
  CHECK(std::abs(rest.omega) < 1e-3);
}

TEST_CASE("open loop at mu = 1 with light wheels, MuJoCo stays within 3 cm of MODEL.md over 10 s") {
  struct Case {
    Torques torques;
    Pose pose;
  };
  const Case cases[] = {
      {{0.02, 0.015}, Pose{}},                  // a gentle left curve (NOTES.md's case)
      {{0.03, -0.01}, Pose{}},                  // turns more: 2.4 turns in 10 s
      {{0.01, 0.025}, Pose{-1.0, 2.0, -2.0}},   // a right curve from another pose
      {{0.04, 0.04}, Pose{0.0, 0.0, 1.0}},      // straight ahead, 2 m
  };
  for (const Case& c : cases) {
    CAPTURE(c.torques.right);
    CAPTURE(c.torques.left);
    const OpenLoop run = open_loop(settings(1.0), c.torques, c.pose);
    MESSAGE("tau ", c.torques.right, " ", c.torques.left, ": max distance ", run.max_distance * 100,
            " cm, heading ", run.engine.theta, " vs ", run.model.theta, " rad, v ", run.engine.v, " vs ",
            run.model.v, " m/s");
    CHECK(run.max_distance < 0.03);
    // The heading: the wheels' spin inertia (0.5 % of the yaw inertia here) and the contacts'
    // give a little less; within 1 % of the turn.
    CHECK(run.engine.theta == doctest::Approx(run.model.theta).epsilon(0.01));
    CHECK(std::abs(run.engine.omega - run.model.omega) < 0.01 * std::abs(run.model.omega) + 1e-3);
  }
}

TEST_CASE("at mu = 0.05 torques beyond traction slip: the pose parts from MODEL.md's") {
  SUBCASE("same torques: the model accelerates at 8 m/s², the tyres cannot push that hard") {
    const OpenLoop run = open_loop(settings(0.05), {3.0, 3.0});
    MESSAGE("3, 3 N·m: MuJoCo x ", run.engine.x, " m, model x ", run.model.x, " m, max distance ",
            run.max_distance, " m");
    CHECK(run.max_distance > 0.10);
    CHECK(run.engine.x < run.model.x - 0.10);
  }
  SUBCASE("unequal torques: it turns less and drifts") {
    const OpenLoop run = open_loop(settings(0.05), {3.0, -1.0});
    MESSAGE("3, -1 N·m: max distance ", run.max_distance, " m, heading ", run.engine.theta, " vs ",
            run.model.theta);
    CHECK(run.engine.theta < run.model.theta - 1.0);
    CHECK(run.max_distance > 0.02);
  }
  SUBCASE("opposite torques: it spins in place more slowly than the model") {
    const OpenLoop run = open_loop(settings(0.05), {3.0, -3.0});
    MESSAGE("3, -3 N·m: heading ", run.engine.theta, " vs ", run.model.theta, " rad");
    CHECK(run.engine.theta < run.model.theta - 1.0);
  }
  SUBCASE("the same torques at mu = 1 grip: the wheels' speed limit is the gap") {
    const OpenLoop run = open_loop(settings(1.0), {3.0, 3.0}, Pose{}, 2.0);
    MESSAGE("3, 3 N·m at mu = 1 for 2 s: max distance ", run.max_distance * 100, " cm");
    CHECK(run.max_distance < 0.05);
  }
}

TEST_CASE("the heading is unwrapped continuously through many turns") {
  for (const double sign : {1.0, -1.0}) {
    CAPTURE(sign);
    MujocoEngine engine(RobotParams{}, settings(1.0), Pose{});
    double previous = engine.state().theta;
    double largest_step = 0;
    for (int i = 0; i < 10000; ++i) {
      engine.step({sign * 0.5, -sign * 0.5});
      const double theta = engine.state().theta;
      largest_step = std::max(largest_step, std::abs(theta - previous));
      CHECK(sign * (theta - previous) >= -1e-9);  // always the same way round
      previous = theta;
    }
    CHECK(largest_step < 0.01);  // 5.1 rad/s at most: 5 mrad a step
    CHECK(sign * previous > 6 * std::numbers::pi);
    const OpenLoop model = open_loop(settings(1.0), {sign * 0.5, -sign * 0.5});
    CHECK(previous == doctest::Approx(model.model.theta).epsilon(0.01));
  }
}

TEST_CASE("a motor at its no-load speed delivers no more torque that way, but brakes") {
  const RobotParams robot;
  MujocoEngine a(robot, settings(1.0), Pose{});
  MujocoEngine b(robot, settings(1.0), Pose{});
  double fastest = 0;
  int steps = 0;
  // Full ahead until both wheels are at or beyond max_wheel_speed at the start of a step.
  while (!(a.wheel_speeds().right >= robot.max_wheel_speed && a.wheel_speeds().left >= robot.max_wheel_speed)) {
    REQUIRE(steps < 5000);
    a.step({0.5, 0.5});
    b.step({0.5, 0.5});
    fastest = std::max({fastest, a.wheel_speeds().right, a.wheel_speeds().left});
    ++steps;
  }
  // Pushing on is the same step as not pushing at all.
  a.step({0.5, 0.5});
  b.step({0.0, 0.0});
  CHECK(same_bits(a.state().x, b.state().x));
  CHECK(same_bits(a.state().v, b.state().v));
  CHECK(same_bits(a.wheel_speeds().right, b.wheel_speeds().right));
  // Held on for 2 s more, the wheels stay at the limit (one step's overshoot at most).
  for (int i = 0; i < 2000; ++i) {
    a.step({0.5, 0.5});
    fastest = std::max({fastest, a.wheel_speeds().right, a.wheel_speeds().left});
  }
  MESSAGE("fastest wheel ", fastest, " rad/s, limit ", robot.max_wheel_speed, ", v ", a.state().v);
  CHECK(fastest < robot.max_wheel_speed + 0.05);
  CHECK(a.wheel_speeds().right > robot.max_wheel_speed - 0.05);
  CHECK(a.state().v < robot.wheel_radius * robot.max_wheel_speed * 1.001);
  // A torque the other way is delivered: it slows the wheels.
  const double before = a.wheel_speeds().right;
  a.step({-0.5, -0.5});
  CHECK(a.wheel_speeds().right < before - 0.001);
}

TEST_CASE("two engines given the same torques give the same bits") {
  for (const MujocoIntegrator integrator : {MujocoIntegrator::euler, MujocoIntegrator::rk4}) {
    MujocoEngine a(RobotParams{}, settings(0.3, integrator), Pose{0.1, 0.2, 0.3});
    MujocoEngine b(RobotParams{}, settings(0.3, integrator), Pose{0.1, 0.2, 0.3});
    bool same = true;
    for (int i = 0; i < 4000; ++i) {
      const Torques tau{1.5 * std::sin(0.003 * i), 1.2 * std::cos(0.005 * i)};
      a.step(tau);
      b.step(tau);
      const RobotState x = a.state(), y = b.state();
      same = same && same_bits(x.x, y.x) && same_bits(x.y, y.y) && same_bits(x.theta, y.theta) &&
             same_bits(x.v, y.v) && same_bits(x.omega, y.omega);
    }
    CHECK(same);
    CHECK(same_bits(a.time(), b.time()));
  }
}

TEST_CASE("the timestep and the integrator are MuJoCo's own, and each stays close to the model") {
  const RobotParams robot;
  const Pose pose;
  CHECK(MujocoEngine::model_xml(robot, settings(1.0, MujocoIntegrator::rk4, 0.002), pose)
            .find(R"(<option timestep="0.002" integrator="RK4")") != std::string::npos);
  CHECK(MujocoEngine::model_xml(robot, settings(0.7), pose).find(R"(integrator="Euler")") != std::string::npos);
  CHECK(MujocoEngine::model_xml(robot, settings(0.7), pose).find(R"(friction="0.7 )") != std::string::npos);

  const OpenLoop euler = open_loop(settings(1.0, MujocoIntegrator::euler), {0.02, 0.015});
  const OpenLoop rk4 = open_loop(settings(1.0, MujocoIntegrator::rk4), {0.02, 0.015});
  const OpenLoop coarse = open_loop(settings(1.0, MujocoIntegrator::euler, 0.002), {0.02, 0.015});
  const OpenLoop fine = open_loop(settings(1.0, MujocoIntegrator::rk4, 0.0005), {0.02, 0.015});
  MESSAGE("max distance: euler 1 ms ", euler.max_distance * 100, " cm, rk4 1 ms ", rk4.max_distance * 100,
          " cm, euler 2 ms ", coarse.max_distance * 100, " cm, rk4 0.5 ms ", fine.max_distance * 100, " cm");
  for (const OpenLoop* run : {&euler, &rk4, &coarse, &fine}) CHECK(run->max_distance < 0.03);
  CHECK_FALSE(same_bits(euler.engine.x, rk4.engine.x));
  CHECK_FALSE(same_bits(euler.engine.x, coarse.engine.x));

  MujocoEngine engine(robot, settings(1.0, MujocoIntegrator::rk4, 0.002), pose);
  for (int i = 0; i < 500; ++i) engine.step({0.02, 0.015});
  CHECK(engine.time() == doctest::Approx(1.0).epsilon(1e-12));
}

TEST_CASE("a robot the model cannot be built from is refused, naming the field") {
  RobotParams robot;
  MujocoParams s = settings(1.0);
  s.wheel_mass = 5.0;  // two of them are the whole 10 kg
  CHECK_THROWS_WITH_AS(MujocoEngine(robot, s, Pose{}), doctest::Contains("plant.mujoco.wheel_mass"),
                       std::invalid_argument);
  s = settings(1.0);
  robot.inertia = 0.001;  // less than the wheels' own yaw inertia
  CHECK_THROWS_WITH_AS(MujocoEngine(robot, s, Pose{}), doctest::Contains("yaw inertia"), std::invalid_argument);
  robot = RobotParams{};
  s.timestep = 0;
  CHECK_THROWS_WITH_AS(MujocoEngine(robot, s, Pose{}), doctest::Contains("plant.mujoco.timestep"),
                       std::invalid_argument);
  // What MuJoCo's own compiler refuses comes back with its message.
  s = settings(1.0);
  robot.wheel_radius = 0;
  CHECK_THROWS_WITH_AS(MujocoEngine(robot, s, Pose{}), doctest::Contains("MuJoCo: Error: sizes must be positive"),
                       std::runtime_error);
}

TEST_CASE("a diverging simulation throws instead of starting over from the pose") {
  SUBCASE("a torque MuJoCo calls huge (> 1e10) and would zero") {
    MujocoEngine engine(RobotParams{}, settings(1.0), Pose{});
    CHECK_THROWS_WITH_AS(engine.step({1e30, 0}), doctest::Contains("diverged at t = 0 s"), std::runtime_error);
  }
  SUBCASE("an acceleration MuJoCo calls huge and would reset the robot") {
    MujocoEngine engine(RobotParams{}, settings(1.0), Pose{});
    CHECK_THROWS_WITH_AS(engine.step({1e9, -1e9}), doctest::Contains("MuJoCo: the simulation diverged"),
                         std::runtime_error);
  }
  MujocoEngine engine(RobotParams{}, settings(1.0), Pose{});
  CHECK_THROWS_AS(engine.step({NAN, 0}), std::invalid_argument);
}

TEST_CASE("an engine moves with its model and data") {
  MujocoEngine a(RobotParams{}, settings(1.0), Pose{});
  a.step({0.1, 0.1});
  const RobotState before = a.state();
  MujocoEngine b = std::move(a);
  CHECK(same_bits(b.state().x, before.x));
  b.step({0.1, 0.1});
  CHECK(b.state().v > before.v);
}
