#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "cdnc/controllers/scorecard.hpp"
#include "cdnc/plant/simulation.hpp"

using namespace cdnc;

namespace {

//! A row with only what the scorecard reads.
Sample row(double t, double x, double y, double x_ref, double y_ref, double e_theta, double tau_r,
           double tau_l, double wheel_r, double wheel_l, double cost) {
  Sample s{};
  s.t = t;
  s.x = x;
  s.y = y;
  s.x_ref = x_ref;
  s.y_ref = y_ref;
  s.e_theta = e_theta;
  s.tau_right = tau_r;
  s.tau_left = tau_l;
  s.wheel_right = wheel_r;
  s.wheel_left = wheel_l;
  s.cost = cost;
  return s;
}

Config hand_config() {
  Config c;
  c.sample_time = 0.5;
  c.scorecard.settle_time = 1.0;  // samples 2 and 3 are settled; 2 on the boundary
  c.robot.max_wheel_speed = 2.0;
  return c;
}

// e_p = 5, 0, 1, 2; e_θ = 0.5, 0.1, −0.3, 0.4; τ² sums 5, 0, 9, 1; costs 1, 3, 5, 7.
// Rows 0 and 2 have a wheel at the clamp (2, and 1.9999999999 within the 1e-9 tolerance).
const std::vector<Sample> kRows = {
    row(0.0, 0, 0, 3, 4, 0.5, 1, 2, 2.0, 0.0, 1),
    row(0.5, 1, 1, 1, 1, 0.1, 0, 0, 1.0, 1.0, 3),
    row(1.0, 0, 0, 0.6, 0.8, -0.3, 3, 0, 0.0, -1.9999999999, 5),
    row(1.5, 1, 0, 3, 0, 0.4, 0, -1, 1.5, 1.5, 7),
};

}  // namespace

TEST_CASE("scorecard by hand (BASELINES.md)") {
  const Metrics m = scorecard(hand_config(), kRows, 1);
  CHECK(m.mse == doctest::Approx(16.0 / 4));
  REQUIRE(m.rms_position);
  CHECK(*m.rms_position == doctest::Approx(std::sqrt((1.0 + 4.0) / 2)));
  CHECK(*m.max_position == doctest::Approx(2.0));
  CHECK(*m.rms_heading == doctest::Approx(std::sqrt((0.09 + 0.16) / 2)));
  CHECK(m.iae_position == doctest::Approx((5.0 + 0 + 1 + 2) * 0.5));
  CHECK(m.effort == doctest::Approx((5.0 + 0 + 9 + 1) / 4));
  CHECK(m.saturated == 0.25);
  CHECK(m.wheel_limited == 0.5);
}

TEST_CASE("settle time: the boundary sample is in within 1e-9, one past it is out") {
  Config c = hand_config();
  c.scorecard.settle_time = 1.0 + 5e-10;  // sample 2 (k·Ts = 1.0) still counts
  CHECK(*scorecard(c, kRows, 0).max_position == doctest::Approx(2.0));
  CHECK(*scorecard(c, kRows, 0).rms_position == doctest::Approx(std::sqrt(2.5)));
  c.scorecard.settle_time = 1.0 + 1e-6;  // only sample 3
  CHECK(*scorecard(c, kRows, 0).rms_position == doctest::Approx(2.0));
  c.scorecard.settle_time = 0;  // every sample
  CHECK(*scorecard(c, kRows, 0).max_position == doctest::Approx(5.0));
  CHECK(*scorecard(c, kRows, 0).rms_heading == doctest::Approx(std::sqrt((0.25 + 0.01 + 0.09 + 0.16) / 4)));
}

TEST_CASE("no settled sample: the settled figures are empty, the others are not") {
  Config c = hand_config();
  c.scorecard.settle_time = 2.0;
  const Metrics m = scorecard(c, kRows, 4);
  CHECK_FALSE(m.rms_position);
  CHECK_FALSE(m.max_position);
  CHECK_FALSE(m.rms_heading);
  CHECK(m.mse == doctest::Approx(4.0));
  CHECK(m.saturated == 1.0);
  CHECK_FALSE(scorecard(c, {}, 0).rms_position);
  CHECK(scorecard(c, {}, 0).mse == 0.0);
}

TEST_CASE("a run's scorecard counts the torques asked beyond the limit") {
  Config config;
  config.trajectory.duration = 2.0;  // 5 samples
  // Open loop: pairs 0 and 3 ask for more than 3 N·m on one wheel; −3 exactly is within.
  const SimulationResult run = simulate_open_loop(config, {{4, 0}, {0, -3}, {1, 1}, {0, -3.5}, {0, 0}});
  CHECK(run.saturated_samples == 2);
  CHECK(run.metrics.saturated == doctest::Approx(2.0 / 5));
  CHECK(run.samples[0].tau_right == 3.0);  // applied, clamped
  CHECK(run.metrics.mse == run.mse);
  CHECK(run.metrics.effort == doctest::Approx((9.0 + 9 + 2 + 9 + 0) / 5));
  CHECK_FALSE(run.metrics.rms_position);  // nothing after 10 s
}
