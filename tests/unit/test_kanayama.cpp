#include <doctest/doctest.h>

#include <cmath>

#include "cdnc/controllers/laws.hpp"

using namespace cdnc;

namespace {
const Weights kTextbook{1, 4, 2, 2.5, 2.5};  // k_x k_y k_θ k_v k_ω
}

TEST_CASE("kanayama velocity command by hand") {
  // e = (0.3, −0.2, 0.1), v_r = 0.4, ω_r = 0.05:
  //   v_c = 0.4 cos 0.1 + 1 · 0.3                 = 0.698001666111…
  //   ω_c = 0.05 + 0.4 (4 · (−0.2) + 2 sin 0.1)   = −0.190133266682…
  const VelocityCommand c = kanayama_command(kTextbook, {{0.3, -0.2, 0.1}, 0.4, 0.05, 0.0, 0.0});
  CHECK(c.v == doctest::Approx(0.6980016661112103).epsilon(1e-14));
  CHECK(c.omega == doctest::Approx(-0.1901332666825375).epsilon(1e-14));
}

TEST_CASE("kanayama on the path gives the reference velocities") {
  const VelocityCommand c = kanayama_command(kTextbook, {{0, 0, 0}, 0.7, -0.3, 0.0, 0.0});
  CHECK(c.v == 0.7);
  CHECK(c.omega == -0.3);
}

TEST_CASE("kanayama's gains act one at a time") {
  const ControlInput in{{0.2, 0.1, -0.5}, 0.5, 0.0, 0.0, 0.0};
  const VelocityCommand base = kanayama_command({0, 0, 0, 1, 1}, in);
  CHECK(base.v == doctest::Approx(0.5 * std::cos(-0.5)));
  CHECK(base.omega == 0.0);
  CHECK(kanayama_command({2, 0, 0, 1, 1}, in).v - base.v == doctest::Approx(2 * 0.2));
  CHECK(kanayama_command({0, 3, 0, 1, 1}, in).omega == doctest::Approx(0.5 * 3 * 0.1));
  CHECK(kanayama_command({0, 0, 3, 1, 1}, in).omega == doctest::Approx(0.5 * 3 * std::sin(-0.5)));
}

TEST_CASE("kanayama torques: command then inversion with k_v, k_omega") {
  Config config;
  use_kind(config, ControllerKind::kanayama);
  // v = 0.2, ω = −0.1 already; v_c, ω_c as in the first case.
  const ControlInput in{{0.3, -0.2, 0.1}, 0.4, 0.05, 0.2, -0.1};
  ControllerMemory memory;
  const Torques tau = control(config, kTextbook, in, memory);
  const double a = 2.5 * (0.6980016661112103 - 0.2);
  const double alpha = 2.5 * (-0.1901332666825375 + 0.1);
  const double linear = 10 * 0.075 * a, angular = 2 * 0.075 * 0.34 * alpha / 0.39;
  CHECK(tau.right == doctest::Approx((linear + angular) / 2).epsilon(1e-13));
  CHECK(tau.left == doctest::Approx((linear - angular) / 2).epsilon(1e-13));
}
