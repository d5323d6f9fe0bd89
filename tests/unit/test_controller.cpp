#include <doctest/doctest.h>

#include <cmath>

#include "cdnc/controllers/controller.hpp"
#include "cdnc/controllers/laws.hpp"

using namespace cdnc;

TEST_CASE("tracking error in the robot frame (eqs. 8-10)") {
  Reference ref;
  ref.x = {1.0};
  ref.y = {1.0};
  ref.theta = {4.0};
  const RobotState s{0.0, 0.0, std::atan(1.0), 0, 0};  // facing the target at 45°
  const TrackingError e = tracking_error(ref, 0, s);
  CHECK(e.x == doctest::Approx(std::sqrt(2.0)));
  CHECK(e.y == doctest::Approx(0.0).epsilon(1e-15));
  CHECK(e.theta == doctest::Approx(4.0 - std::atan(1.0) - 2 * M_PI));  // wrapped
}

TEST_CASE("cost terms of eq. 21") {
  Reference ref;
  ref.wheel_right = {2.0};
  ref.wheel_left = {1.0};
  const auto terms = cost_terms(ref, 0, {0.1, -0.2, 0.3}, {1.5, 3.0});
  CHECK(terms[0] == doctest::Approx(0.01));
  CHECK(terms[1] == doctest::Approx(0.04));
  CHECK(terms[2] == doctest::Approx(0.09));
  CHECK(terms[3] == doctest::Approx(0.25));
  CHECK(terms[4] == doctest::Approx(4.0));
  CHECK(sample_cost(terms) == doctest::Approx(4.39));
}

TEST_CASE("dynamic inversion by hand (BASELINES.md)") {
  RobotParams robot;  // m 10, I 0.34, r 0.075, L 0.39
  // a = 2 (0.5 − 0.1) = 0.8, α = 3 (0.2 − (−0.1)) = 0.9
  const Torques tau = dynamic_inversion(robot, 2.0, 3.0, {0.5, 0.2}, 0.1, -0.1);
  const double linear = 10 * 0.075 * 0.8;              // m r a = 0.6
  const double angular = 2 * 0.075 * 0.34 * 0.9 / 0.39; // 2 r I α / L = 0.11769…
  CHECK(tau.right == doctest::Approx((linear + angular) / 2).epsilon(1e-15));
  CHECK(tau.left == doctest::Approx((linear - angular) / 2).epsilon(1e-15));
  CHECK(tau.right == doctest::Approx(0.358846153846154).epsilon(1e-13));
  // the plant's own equations give back the accelerations asked for
  CHECK((tau.right + tau.left) / (robot.mass * robot.wheel_radius) == doctest::Approx(0.8).epsilon(1e-14));
  CHECK(robot.track_width * (tau.right - tau.left) / (2 * robot.wheel_radius * robot.inertia) ==
        doctest::Approx(0.9).epsilon(1e-14));
}

TEST_CASE("control picks the law of controller.kind and applies the torque limit") {
  Config config;
  const ControlInput in{{0.3, -0.2, 0.1}, 0.4, 0.05, 0.0, 0.0};
  ControllerMemory memory;
  SUBCASE("cdnc") {
    Weights w(kWeightCount);
    w[0] = 1.0;
    w[9] = 2.0;
    const Torques tau = control(config, w, in, memory);
    CHECK(tau.right == doctest::Approx(2 * std::tanh(0.3 / 2)).epsilon(1e-14));
    CHECK(memory.error.x == 0.3);  // the network's memory moved
  }
  SUBCASE("kanayama") {
    use_kind(config, ControllerKind::kanayama);
    const Weights w{1, 4, 2, 2.5, 2.5};
    const Torques tau = control(config, w, in, memory);
    const Torques expected = dynamic_inversion(config.robot, 2.5, 2.5, kanayama_command(w, in), 0, 0);
    CHECK(tau.right == expected.right);
    CHECK(tau.left == expected.left);
    CHECK(memory.error.x == 0.0);  // memoryless
  }
  SUBCASE("ramsete") {
    use_kind(config, ControllerKind::ramsete);
    const Weights w{2, 0.7, 1.5, 3.5};
    const Torques tau = control(config, w, in, memory);
    const Torques expected = dynamic_inversion(config.robot, 1.5, 3.5, ramsete_command(w, in), 0, 0);
    CHECK(tau.right == expected.right);
    CHECK(tau.left == expected.left);
  }
  SUBCASE("the limit clamps what the law asks") {
    use_kind(config, ControllerKind::kanayama);
    config.controller.torque_limit = 0.01;
    const Weights w{10, 20, 10, 5, 5};
    const Torques asked = requested_torques(config, w, in, memory);
    CHECK(exceeds(asked, 0.01));
    const Torques tau = control(config, w, in, memory);
    CHECK(std::abs(tau.right) == 0.01);
    CHECK(tau.right == std::clamp(asked.right, -0.01, 0.01));
    CHECK(tau.left == std::clamp(asked.left, -0.01, 0.01));
  }
}
