#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "cdnc/config.hpp"

using namespace cdnc;

namespace {

//! The message validate() gives for a configuration changed by `edit`, or "" if it passes.
std::string rejection(const std::function<void(Config&)>& edit, std::string* field = nullptr) {
  Config config;
  edit(config);
  try {
    validate_for_tuning(config);
  } catch (const ConfigError& e) {
    if (field) *field = e.field();
    return e.what();
  }
  return "";
}

struct Case {
  const char* field;
  std::function<void(Config&)> edit;
  const char* message;
};

}  // namespace

TEST_CASE("the defaults are those of MODEL.md and pass validation") {
  const Config c;
  CHECK(c.robot.wheel_radius == 0.075);
  CHECK(c.robot.track_width == 0.39);
  CHECK(c.robot.mass == 10.0);
  CHECK(c.robot.inertia == 0.34);
  CHECK(c.robot.max_wheel_speed == 13.33);
  CHECK(c.sample_time == 0.4);
  CHECK(c.substeps == 10);
  CHECK(sample_count(c) == 300);
  CHECK(c.controller.torque_limit == 3.0);
  CHECK(c.pso.particles == 20);
  CHECK(c.pso.iterations == 25);
  CHECK(c.tuning.horizon == 20);
  CHECK(c.pso.upper[16] == 0.99);
  CHECK_NOTHROW(validate_for_tuning(c));
}

TEST_CASE("every validation message names the field, the value and the rule") {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  constexpr double inf = std::numeric_limits<double>::infinity();
  const Case cases[] = {
      {"pso.particles", [](Config& c) { c.pso.particles = 0; }, "pso.particles must be between 1 and 1000, got 0"},
      {"pso.particles", [](Config& c) { c.pso.particles = 1001; }, "got 1001"},
      {"pso.iterations", [](Config& c) { c.pso.iterations = 0; }, "pso.iterations must be between 1 and 10000, got 0"},
      {"pso.inertia", [](Config& c) { c.pso.inertia = -0.1; }, "pso.inertia must be between 0 and 2, got -0.1"},
      {"pso.c1", [](Config& c) { c.pso.c1 = 11; }, "pso.c1 must be between 0 and 10"},
      {"pso.c2", [](Config& c) { c.pso.c2 = nan; }, "pso.c2 must be a finite number"},
      {"pso.velocity_clamp", [](Config& c) { c.pso.velocity_clamp = 0; }, "pso.velocity_clamp must be greater than 0"},
      {"pso.lower[3]", [](Config& c) { c.pso.lower[3] = inf; }, "v24's lower bound (pso.lower[3]) must be a finite number"},
      {"pso.upper[2]", [](Config& c) { c.pso.upper[2] = -4; }, "v13's upper bound (pso.upper[2]) must be at least its lower bound -3, got -4"},
      {"robot.wheel_radius", [](Config& c) { c.robot.wheel_radius = 0; }, "robot.wheel_radius must be greater than 0 and at most 10, got 0"},
      {"robot.track_width", [](Config& c) { c.robot.track_width = -1; }, "robot.track_width must be greater than 0"},
      {"robot.mass", [](Config& c) { c.robot.mass = -1; }, "robot.mass must be greater than 0 and at most 1000000, got -1"},
      {"robot.inertia", [](Config& c) { c.robot.inertia = inf; }, "robot.inertia must be a finite number"},
      {"robot.max_wheel_speed", [](Config& c) { c.robot.max_wheel_speed = 0; }, "robot.max_wheel_speed must be greater than 0"},
      {"trajectory.radius", [](Config& c) { c.trajectory.radius = 0; }, "trajectory.radius must be greater than 0"},
      {"trajectory.amplitude", [](Config& c) { c.trajectory.amplitude = -2; }, "trajectory.amplitude must be greater than 0"},
      {"trajectory.period", [](Config& c) { c.trajectory.period = 0; }, "trajectory.period must be greater than 0"},
      {"trajectory.duration", [](Config& c) { c.trajectory.duration = 0; }, "trajectory.duration must be greater than 0"},
      {"trajectory.duration", [](Config& c) { c.trajectory.duration = 0.1; }, "must give between 1 and 100000 samples, got 0"},
      {"sample_time", [](Config& c) { c.sample_time = 0; }, "sample_time must be greater than 0 and at most 60, got 0"},
      {"substeps", [](Config& c) { c.substeps = 0; }, "substeps must be between 1 and 1000, got 0"},
      {"substeps", [](Config& c) { c.trajectory.duration = 40000; c.substeps = 1000; }, "samples × substeps must be at most"},
      {"initial_pose.x", [](Config& c) { c.initial_pose.x = nan; }, "initial_pose.x must be a finite number"},
      {"initial_pose.y", [](Config& c) { c.initial_pose.y = 2e6; }, "initial_pose.y must be between -1000000 and 1000000"},
      {"initial_pose.theta", [](Config& c) { c.initial_pose.theta = 1e4; }, "initial_pose.theta must be between"},
      {"disturbance.amplitude", [](Config& c) { c.disturbance.amplitude = 101; }, "disturbance.amplitude must be between -100 and 100, got 101"},
      {"disturbance.frequency", [](Config& c) { c.disturbance.frequency = inf; }, "disturbance.frequency must be a finite number"},
      {"controller.torque_limit", [](Config& c) { c.controller.torque_limit = 0; }, "controller.torque_limit must be greater than 0"},
      {"tuning.horizon", [](Config& c) { c.tuning.horizon = 0; }, "tuning.horizon must be between 1 and 1000, got 0"},
      {"tuning.warmup_iterations", [](Config& c) { c.tuning.warmup_iterations = 0; }, "tuning.warmup_iterations must be between 1 and 100000, got 0"},
      {"tuning.terminal_weight", [](Config& c) { c.tuning.terminal_weight = -1; }, "tuning.terminal_weight must be between 0 and 1000000, got -1"},
      {"tuning.discount", [](Config& c) { c.tuning.discount = 0; }, "tuning.discount must be greater than 0 and at most 1, got 0"},
      {"tuning.discount", [](Config& c) { c.tuning.discount = 1.5; }, "tuning.discount must be greater than 0 and at most 1, got 1.5"},
      {"tuning.cost_weights[4]", [](Config& c) { c.tuning.cost_weights[4] = -1; }, "tuning.cost_weights[4] must be between 0 and 1000000, got -1"},
      {"tuning.first_weight", [](Config& c) { c.tuning.first_weight = 0; }, "tuning.first_weight must be greater than 0 and at most 1000000, got 0"},
      {"tuning.first_weight", [](Config& c) { c.tuning.first_weight = nan; }, "tuning.first_weight must be a finite number"},
      {"tuning.first_weight", [](Config& c) { c.tuning.first_weight = 2e6; }, "tuning.first_weight must be greater than 0 and at most 1000000, got 2000000"},
      {"tuning.horizon_cost_weights[2]", [](Config& c) { c.tuning.horizon_cost_weights[2] = -0.5; }, "tuning.horizon_cost_weights[2] must be between 0 and 1000000, got -0.5"},
      {"tuning.horizon_cost_weights[0]", [](Config& c) { c.tuning.horizon_cost_weights[0] = inf; }, "tuning.horizon_cost_weights[0] must be a finite number"},
      {"pso.iterations", [](Config& c) { c.pso.particles = 1000; c.pso.iterations = 1000; }, "the cap is"},
      {"pso.lower", [](Config& c) { c.controller.kind = ControllerKind::kanayama; }, "pso.lower must have 5 values for controller.kind kanayama, got 17"},
      {"pso.upper", [](Config& c) { use_kind(c, ControllerKind::ramsete); c.pso.upper = Weights{1, 1, 1}; }, "pso.upper must have 4 values for controller.kind ramsete, got 3"},
      {"pso.upper[1]", [](Config& c) { use_kind(c, ControllerKind::ramsete); c.pso.upper[1] = -1; }, "zeta's upper bound (pso.upper[1]) must be at least its lower bound 0, got -1"},
      {"scorecard.settle_time", [](Config& c) { c.scorecard.settle_time = nan; }, "scorecard.settle_time must be a finite number"},
      {"scorecard.settle_time", [](Config& c) { c.scorecard.settle_time = 2e6; }, "scorecard.settle_time must be between 0 and 1000000, got 2000000"},
  };
  for (const Case& test : cases) {
    std::string field;
    const std::string message = rejection(test.edit, &field);
    CAPTURE(test.field);
    CAPTURE(message);
    CHECK(field == test.field);
    CHECK(message.find(test.message) != std::string::npos);
  }
}

TEST_CASE("validation reports every invalid field at once, each once, the first as field()") {
  Config c;
  c.robot.mass = -5;
  c.pso.particles = 0;
  c.pso.lower[0] = 5;  // above v11's upper bound 3
  c.sample_time = 0;   // the sample count it spoils is not reported again
  const std::vector<FieldError> errors = validation_errors(c);
  REQUIRE(errors.size() == 4);
  CHECK(errors[0].field == "robot.mass");
  CHECK(errors[1].field == "sample_time");
  CHECK(errors[2].field == "pso.particles");
  CHECK(errors[3].field == "pso.upper[0]");
  CHECK(errors[3].message == "v11's upper bound (pso.upper[0]) must be at least its lower bound 5, got 3");
  try {
    validate(c);
    FAIL("validate accepted an invalid configuration");
  } catch (const ConfigError& e) {
    CHECK(e.field() == "robot.mass");
    CHECK(std::string(e.what()) == errors[0].message);
    CHECK(e.errors().size() == 4);
  }
  CHECK(validation_errors(Config{}).empty());
}

TEST_CASE("the tuning-work cap counts what the run integrates") {
  Config c;
  // 300 samples × 20 particles × 26 evaluations × 20 horizon × 10 substeps, plus the warm-up.
  CHECK(tuning_work(c) == doctest::Approx((300.0 * 20 * 26 + 20 * (375 - 25)) * 20 * 10));
  c.tuning.mode = TuningMode::offline;
  CHECK(tuning_work(c) == doctest::Approx((20.0 * 26 + 1) * 300 * 10));
}
