#include <doctest/doctest.h>

#include <cmath>

#include "cdnc/controller.hpp"

using namespace cdnc;

TEST_CASE("zero weights give zero torque") {
  ControllerMemory memory;
  const Torques tau = control(Weights{}, {0.3, -0.2, 1.0}, memory, 3.0);
  CHECK(tau.right == 0.0);
  CHECK(tau.left == 0.0);
}

TEST_CASE("network output by hand (eqs. 11-20)") {
  Weights w{};
  w[0] = 1.0;   // v11: e_x
  w[1] = 0.5;   // v12: e_x + e_x(k-1)
  w[2] = 2.0;   // v13: e_x - e_x(k-1)
  w[6] = 1.0;   // v37: e_theta
  w[9] = 2.0;   // w11: o_x -> net1
  w[14] = -1.0; // w23: o_theta -> net2
  w[15] = 0.5;  // M1
  w[16] = 0.25; // M2
  ControllerMemory memory;
  const TrackingError e0{0.4, 0.0, 0.2};
  const Torques t0 = control(w, e0, memory, 3.0);
  const double ox0 = 2 / (1 + std::exp(-(0.4 + 0.5 * 0.4 + 2 * 0.4))) - 1;  // bipolar sigmoid
  const double ot0 = 2 / (1 + std::exp(-0.2)) - 1;
  CHECK(t0.right == doctest::Approx(2 * ox0).epsilon(1e-14));
  CHECK(t0.left == doctest::Approx(-ot0).epsilon(1e-14));
  CHECK(memory.error.x == 0.4);
  CHECK(memory.torques.right == t0.right);

  const TrackingError e1{0.1, 0.0, -0.3};
  const Torques t1 = control(w, e1, memory, 3.0);
  const double ox1 = 2 / (1 + std::exp(-(0.1 + 0.5 * (0.1 + 0.4) + 2 * (0.1 - 0.4)))) - 1;
  const double ot1 = 2 / (1 + std::exp(0.3)) - 1;
  CHECK(t1.right == doctest::Approx(2 * ox1 + 0.5 * t0.right).epsilon(1e-14));
  CHECK(t1.left == doctest::Approx(-ot1 + 0.25 * t0.left).epsilon(1e-14));
}

TEST_CASE("torques saturate and the network remembers the clamped value") {
  Weights w{};
  w[0] = 3;
  w[9] = 3;   // net1 up to 3
  w[12] = -3; // net2 down to -3
  w[15] = 0.99;
  w[16] = 0.99;
  ControllerMemory memory;
  Torques tau{};
  for (int k = 0; k < 50; ++k) tau = control(w, {5.0, 0, 0}, memory, 2.5);
  CHECK(tau.right == 2.5);
  CHECK(tau.left == -2.5);
  CHECK(memory.torques.right == 2.5);
}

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
