#include <doctest/doctest.h>

#include <cmath>

#include "cdnc/controllers/mpc.hpp"
#include "cdnc/plant/simulation.hpp"

using namespace cdnc;

namespace {
const Weights kSomeWeights = {0.5, 0.1, 0.2, 0.3, 0.1, 0.2, 1.0, 0.2, 0.3, 1.5, 0.5, 1.0, 1.5, -0.5, -1.0, 0.3, 0.3};
}

TEST_CASE("a closed-loop run has one row per sample, in the documented columns") {
  const SimulationResult run = simulate(Config{}, kSomeWeights);
  REQUIRE(run.samples.size() == 300);
  CHECK(run.outcome == Outcome::completed);
  CHECK(kSampleColumns.size() == 17);
  CHECK(kSampleColumns.front().name == "t");
  CHECK(kSampleColumns.back().name == "cost");
  const Sample& first = run.samples.front();
  CHECK(first.t == 0.0);
  CHECK(first.x == 0.2);
  CHECK(first.x_ref == doctest::Approx(0.5));
  CHECK(first.e_x == doctest::Approx(0.3));
  CHECK(first.e_theta == doctest::Approx(-1.4726).epsilon(1e-4));
  CHECK(run.samples[299].t == doctest::Approx(119.6));
  double total = 0;
  for (const Sample& s : run.samples) total += s.cost;
  CHECK(run.mse == doctest::Approx(total / 300).epsilon(1e-15));
}

TEST_CASE("the row's cost is eq. 21 of its own columns") {
  Config config;
  const SimulationResult run = simulate(config, kSomeWeights);
  const Reference ref = make_reference(config.trajectory, config.robot, config.sample_time, 300);
  for (int k : {0, 1, 17, 150, 299}) {
    const Sample& s = run.samples[k];
    const double dr = ref.wheel_right[k] - s.wheel_right;
    const double dl = ref.wheel_left[k] - s.wheel_left;
    CAPTURE(k);
    CHECK(s.cost == doctest::Approx(s.e_x * s.e_x + s.e_y * s.e_y + s.e_theta * s.e_theta + dr * dr + dl * dl));
    CHECK(s.wheel_right == doctest::Approx((s.v + s.omega * config.robot.track_width / 2) / config.robot.wheel_radius));
  }
}

TEST_CASE("open loop: one sample a pair, torques saturated, too many pairs rejected") {
  Config config;
  config.disturbance.amplitude = 0;
  std::vector<Torques> torques(5, {5.0, 5.0});  // beyond the 3 N·m limit
  const SimulationResult run = simulate_open_loop(config, torques);
  REQUIRE(run.samples.size() == 5);
  CHECK(run.samples[0].tau_right == 3.0);
  const double a = 6.0 / (config.robot.mass * config.robot.wheel_radius);
  CHECK(run.samples[1].v == doctest::Approx(std::min(a * 0.4, 0.075 * 13.33)));
  CHECK(run.samples[1].theta == 0.0);

  std::vector<Torques> too_many(301);
  CHECK_THROWS_WITH_AS(simulate_open_loop(config, too_many), doctest::Contains("torques must have at most 300 pairs"),
                       ConfigError);
}

TEST_CASE("zero torques and no disturbance: the robot stays where it is") {
  Config config;
  config.disturbance.amplitude = 0;
  const SimulationResult run = simulate_open_loop(config, std::vector<Torques>(10));
  for (const Sample& s : run.samples) {
    CHECK(s.x == 0.2);
    CHECK(s.y == 0.0);
    CHECK(s.v == 0.0);
  }
}

TEST_CASE("episode cost with unit weights is the run's MSE, and the bound cuts it short") {
  Config config;
  const RunGrid grid = make_run_grid(config);
  const double mse = simulate(config, grid, kSomeWeights).mse;
  CHECK(episode_cost(config, grid, kSomeWeights, INFINITY) == doctest::Approx(mse).epsilon(1e-12));
  CHECK(std::isinf(episode_cost(config, grid, kSomeWeights, mse / 2)));
}

TEST_CASE("a duration that is not a multiple of the sample time rounds to the nearest sample") {
  Config config;
  config.trajectory.duration = 10.1;  // 25.25 samples
  CHECK(simulate(config, Weights(kWeightCount)).samples.size() == 25);
  config.trajectory.duration = 10.3;  // 25.75
  CHECK(simulate(config, Weights(kWeightCount)).samples.size() == 26);
}

// Golden series from tests/golden/reference_model.py, an independent Python implementation of
// MODEL.md (tests/golden/golden_values.txt); check_simulate.py compares whole runs.
TEST_CASE("golden open-loop series: zero torques, default configuration") {
  const SimulationResult run = simulate_open_loop(Config{}, std::vector<Torques>(5));
  REQUIRE(run.samples.size() == 5);
  CHECK(run.samples[1].x == doctest::Approx(2.0151646589359498e-01).epsilon(1e-13));
  CHECK(run.samples[1].y == doctest::Approx(1.1498350536304690e-06).epsilon(1e-13));
  CHECK(run.samples[1].theta == doctest::Approx(1.5164664748358047e-03).epsilon(1e-13));
  CHECK(run.samples[4].x == doctest::Approx(2.0999130778116556e-01).epsilon(1e-13));
  CHECK(run.samples[4].cost == doctest::Approx(1.1314011977440625e+01).epsilon(1e-13));
  CHECK(run.mse == doctest::Approx(1.0988769796996191e+01).epsilon(1e-13));
}

TEST_CASE("golden closed-loop series: fixed weights, default configuration") {
  const SimulationResult run = simulate(Config{}, kSomeWeights);
  const auto& s = run.samples;
  CHECK(s[0].tau_right == doctest::Approx(-6.2294872411565838e-01).epsilon(1e-13));
  CHECK(s[0].tau_left == doctest::Approx(9.8123061971881609e-01).epsilon(1e-13));
  CHECK(s[1].theta == doctest::Approx(-9.7643957880335752e-01).epsilon(1e-13));
  CHECK(s[1].cost == doctest::Approx(3.3417921754729605e+02).epsilon(1e-13));
  CHECK(s[2].x == doctest::Approx(2.3193898797659934e-01).epsilon(1e-13));
  CHECK(s[50].x == doctest::Approx(1.9897562646768157e+00).epsilon(1e-12));
  CHECK(s[50].tau_right == doctest::Approx(1.9014601204374688e+00).epsilon(1e-12));
  // This run slams the wheel limits, so rounding differences grow; a looser check at the end.
  CHECK(s[299].x == doctest::Approx(1.2785789069804041e+00).epsilon(1e-7));
  CHECK(s[299].cost == doctest::Approx(2.6929810455533851e+02).epsilon(1e-7));
  CHECK(run.mse == doctest::Approx(2.7299288237182935e+02).epsilon(1e-8));
}

TEST_CASE("reference figures of BASELINES.md: textbook gains on the default configuration") {
  for (auto [kind_, mse] : {std::pair{ControllerKind::kanayama, 0.4010}, {ControllerKind::ramsete, 0.3177}}) {
    const ControllerKind kind = kind_;
    const Config config = default_config(kind);
    const SimulationResult run = simulate(config, *controller_info(kind).defaults);
    CHECK(run.outcome == Outcome::completed);
    CHECK(run.samples.size() == 300);
    CHECK(run.mse == doctest::Approx(mse).epsilon(2e-4));
    CHECK(run.metrics.mse == run.mse);
  }
}

TEST_CASE("simulate refuses weights of another kind's length") {
  Config config = default_config(ControllerKind::ramsete);
  CHECK_THROWS_WITH_AS(simulate(config, Weights{1, 4, 2, 2.5, 2.5}),
                       "weights must have 4 values for controller.kind ramsete, got 5", ConfigError);
  CHECK_THROWS_WITH_AS(simulate(Config{}, Weights{2, 0.7, 2.5, 2.5}),
                       "weights must have 17 values for controller.kind cdnc, got 4", ConfigError);
}

TEST_CASE("a baseline's episode cost is its simulate MSE") {
  for (ControllerKind kind : {ControllerKind::kanayama, ControllerKind::ramsete}) {
    Config config = default_config(kind);
    config.trajectory.duration = 20;
    const RunGrid grid = make_run_grid(config);
    const Weights& gains = *controller_info(kind).defaults;
    const double mse = simulate(config, grid, gains).mse;
    CHECK(episode_cost(config, grid, gains, INFINITY) == doctest::Approx(mse).epsilon(1e-12));
  }
}

TEST_CASE("a request's stop hook ends the run at that sample, cancelled, the rows before it kept") {
  for (const ControllerKind kind : {ControllerKind::cdnc, ControllerKind::mpc}) {
    SimulationRequest request;
    request.config = default_config(kind);
    request.config.trajectory.duration = 8.0;
    request.weights = kind == ControllerKind::mpc ? mpc_weights(MpcParams{}) : kSomeWeights;
    const SimulationResult whole = simulate(request);
    REQUIRE(whole.outcome == Outcome::completed);
    int asked = 0;
    request.stop = [&asked] { return ++asked > 5; };
    const SimulationResult cut = simulate(request);
    CHECK(cut.outcome == Outcome::cancelled);
    REQUIRE(cut.samples.size() == 5);
    for (std::size_t k = 0; k < cut.samples.size(); ++k) CHECK(cut.samples[k].x == whole.samples[k].x);
  }
  // The open loop asks it too.
  SimulationRequest open;
  open.torques = std::vector<Torques>(10, Torques{0.1, 0.1});
  open.stop = [] { return true; };
  const SimulationResult none = simulate(open);
  CHECK(none.outcome == Outcome::cancelled);
  CHECK(none.samples.empty());
}
