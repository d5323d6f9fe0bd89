#include <doctest/doctest.h>

#include <cmath>

#include "cdnc/controllers/laws.hpp"

using namespace cdnc;

namespace {
const Weights kTextbook{2, 0.7, 2.5, 2.5};  // b ζ k_v k_ω
}

TEST_CASE("ramsete velocity command by hand") {
  // e = (0.3, −0.2, 0.1), v_r = 0.4, ω_r = 0.05:
  //   k   = 2 · 0.7 · sqrt(0.05² + 2 · 0.4²)                  = 0.795047168412…
  //   v_c = 0.4 cos 0.1 + k · 0.3                              = 0.636515816634…
  //   ω_c = 0.05 + k · 0.1 + 2 · 0.4 · (sin 0.1 / 0.1) · (−0.2) = −0.030228749793…
  const VelocityCommand c = ramsete_command(kTextbook, {{0.3, -0.2, 0.1}, 0.4, 0.05, 0.0, 0.0});
  CHECK(c.v == doctest::Approx(0.6365158166348218).epsilon(1e-14));
  CHECK(c.omega == doctest::Approx(-0.0302287497937212).epsilon(1e-13));
}

TEST_CASE("ramsete's sinc is 1 at e_theta = 0") {
  // ω_c = 0.05 + k · 0 + 2 · 0.4 · 1 · (−0.2) = −0.11
  const VelocityCommand c = ramsete_command(kTextbook, {{0.3, -0.2, 0.0}, 0.4, 0.05, 0.0, 0.0});
  CHECK(std::isfinite(c.omega));
  CHECK(c.omega == doctest::Approx(-0.11).epsilon(1e-14));
}

TEST_CASE("ramsete on the path gives the reference velocities") {
  const VelocityCommand c = ramsete_command(kTextbook, {{0, 0, 0}, 0.7, -0.3, 0.0, 0.0});
  CHECK(c.v == 0.7);
  CHECK(c.omega == -0.3);
}

TEST_CASE("ramsete with zeta 0 has no proportional gain") {
  const VelocityCommand c = ramsete_command({2, 0, 1, 1}, {{0.3, 0.0, 0.2}, 0.4, 0.05, 0.0, 0.0});
  CHECK(c.v == doctest::Approx(0.4 * std::cos(0.2)));
  CHECK(c.omega == 0.05);
}

TEST_CASE("ramsete torques use k_v and k_omega (weights 3 and 4)") {
  Config config;
  use_kind(config, ControllerKind::ramsete);
  const ControlInput in{{0.3, -0.2, 0.1}, 0.4, 0.05, 0.1, 0.0};
  ControllerMemory memory;
  const Torques tau = control(config, {2, 0.7, 1.0, 4.0}, in, memory);
  const double a = 1.0 * (0.6365158166348218 - 0.1);
  const double alpha = 4.0 * (-0.0302287497937212);
  const double linear = 10 * 0.075 * a, angular = 2 * 0.075 * 0.34 * alpha / 0.39;
  CHECK(tau.right == doctest::Approx((linear + angular) / 2).epsilon(1e-12));
  CHECK(tau.left == doctest::Approx((linear - angular) / 2).epsilon(1e-12));
}
