#include <doctest/doctest.h>

#include <cmath>

#include "cdnc/controllers/laws.hpp"

using namespace cdnc;

TEST_CASE("zero weights give zero torque") {
  ControllerMemory memory;
  const Torques tau = cdnc_network(Weights(kWeightCount), {0.3, -0.2, 1.0}, memory, 3.0);
  CHECK(tau.right == 0.0);
  CHECK(tau.left == 0.0);
}

TEST_CASE("network output by hand (eqs. 11-20)") {
  Weights w(kWeightCount);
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
  const Torques t0 = cdnc_network(w, e0, memory, 3.0);
  const double ox0 = 2 / (1 + std::exp(-(0.4 + 0.5 * 0.4 + 2 * 0.4))) - 1;  // bipolar sigmoid
  const double ot0 = 2 / (1 + std::exp(-0.2)) - 1;
  CHECK(t0.right == doctest::Approx(2 * ox0).epsilon(1e-14));
  CHECK(t0.left == doctest::Approx(-ot0).epsilon(1e-14));
  CHECK(memory.error.x == 0.4);
  CHECK(memory.torques.right == t0.right);

  const TrackingError e1{0.1, 0.0, -0.3};
  const Torques t1 = cdnc_network(w, e1, memory, 3.0);
  const double ox1 = 2 / (1 + std::exp(-(0.1 + 0.5 * (0.1 + 0.4) + 2 * (0.1 - 0.4)))) - 1;
  const double ot1 = 2 / (1 + std::exp(0.3)) - 1;
  CHECK(t1.right == doctest::Approx(2 * ox1 + 0.5 * t0.right).epsilon(1e-14));
  CHECK(t1.left == doctest::Approx(-ot1 + 0.25 * t0.left).epsilon(1e-14));
}

TEST_CASE("the network asks beyond the limit but remembers the clamped value") {
  Weights w(kWeightCount);
  w[0] = 3;
  w[9] = 3;   // net1 up to 3
  w[12] = -3; // net2 down to -3
  w[15] = 0.99;
  w[16] = 0.99;
  ControllerMemory memory;
  Torques tau{};
  for (int k = 0; k < 50; ++k) tau = cdnc_network(w, {5.0, 0, 0}, memory, 2.5);
  // net1 ≈ 3 tanh(7.5) plus 0.99 × the remembered 2.5: asked for more than the limit.
  CHECK(tau.right == doctest::Approx(3 * std::tanh(7.5) + 0.99 * 2.5).epsilon(1e-12));
  CHECK(tau.left == doctest::Approx(-3 * std::tanh(7.5) - 0.99 * 2.5).epsilon(1e-12));
  CHECK(memory.torques.right == 2.5);
  CHECK(memory.torques.left == -2.5);
  CHECK(saturate(tau, 2.5).right == 2.5);
}
