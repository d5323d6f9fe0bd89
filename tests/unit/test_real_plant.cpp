// The real plant of PLANT.md, worked by hand: latency's first samples, the lag's exact step
// response, a mismatched robot that equals the nominal one, validation naming each field.
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "cdnc/plant/simulation.hpp"
#include "cdnc/tuning/tuning.hpp"
#include "same_bits.hpp"

using namespace cdnc;
using cdnc::testing::same_bytes;

namespace {

//! A short open-loop run with the disturbance off, so that hand arithmetic can follow it.
Config quiet(double duration = 4.0) {
  Config config;
  config.trajectory.duration = duration;
  config.disturbance.amplitude = 0;
  return config;
}

std::vector<Torques> step_torques(int n, Torques torques) { return std::vector<Torques>(n, torques); }

std::string first_error(const Config& config) {
  const auto errors = validation_errors(config);
  return errors.empty() ? std::string() : errors.front().field + ": " + errors.front().message;
}

}  // namespace

TEST_CASE("a plant at its defaults is MODEL.md's, bit for bit, and adds no columns") {
  Config config;
  config.controller.kind = ControllerKind::kanayama;
  use_kind(config, ControllerKind::kanayama);
  Config spelled = config;
  spelled.plant.substeps = config.substeps;
  spelled.plant.sensing.seed = 99;  // no σ: no draw
  spelled.plant.mujoco.friction = 0.3;  // engine model: unused
  const Weights gains = *controller_info(ControllerKind::kanayama).defaults;
  const SimulationResult a = simulate(config, gains), b = simulate(spelled, gains);
  CHECK(same_bytes(a.samples, b.samples));
  CHECK(a.mse == b.mse);
  CHECK_FALSE(b.columns.measured);
  CHECK_FALSE(b.columns.applied);
  CHECK(sample_columns(b.columns).size() == kSampleColumns.size());
}

TEST_CASE("a mismatched robot equal to the nominal one changes nothing") {
  Config config;
  config.plant.mass = config.robot.mass;
  config.plant.inertia = config.robot.inertia;
  config.plant.wheel_radius = config.robot.wheel_radius;
  config.plant.track_width = config.robot.track_width;
  const Weights weights = {0.5, 0.1, 0.2, 0.3, 0.1, 0.2, 1.0, 0.2, 0.3, 1.5, 0.5, 1.0, 1.5, -0.5, -1.0, 0.3, 0.3};
  CHECK(same_bytes(simulate(Config{}, weights).samples, simulate(config, weights).samples));
  config.plant.mass = 12.0;  // now it is heavier: the same torques move it less
  const SimulationResult open = simulate_open_loop(config, step_torques(5, {0.1, 0.1}));
  const SimulationResult nominal = simulate_open_loop(Config{}, step_torques(5, {0.1, 0.1}));
  CHECK(open.samples[4].v < nominal.samples[4].v);
  CHECK(open.samples[4].v == doctest::Approx(nominal.samples[4].v * 10.0 / 12.0).epsilon(1e-3));
}

TEST_CASE("a sensing latency shows the controller the state of t_k minus the latency") {
  Config config = quiet();
  config.plant.sensing.latency = 0.8;  // two samples (the plant's step is 0.04 s)
  const SimulationResult run = simulate_open_loop(config, step_torques(10, {0.1, 0.1}));
  REQUIRE(run.columns.measured);
  CHECK_FALSE(run.columns.applied);
  // Before t_0 + latency the controller sees t_0's state; after, the state of two rows before.
  for (int k : {0, 1}) {
    CAPTURE(k);
    CHECK(run.samples[k].x_meas == run.samples[0].x);
    CHECK(run.samples[k].v_meas == 0.0);
  }
  for (int k = 2; k < 10; ++k) {
    CAPTURE(k);
    CHECK(run.samples[k].x_meas == run.samples[k - 2].x);
    CHECK(run.samples[k].v_meas == run.samples[k - 2].v);
  }
  // A latency between samples reads the plant's own step boundaries.
  config.plant.sensing.latency = 0.2;
  const SimulationResult half = simulate_open_loop(config, step_torques(10, {0.1, 0.1}));
  const double a = 2 * 0.1 / (10.0 * 0.075);  // (τ_r + τ_l) / (m r) [m/s²], below the wheel clamp
  CHECK(half.samples[3].v_meas == doctest::Approx(a * (3 * 0.4 - 0.2)).epsilon(1e-12));
}

TEST_CASE("an actuator latency applies the torque of t_k from t_k plus the latency, zero before") {
  Config config = quiet();
  config.plant.actuator.latency = 0.4;
  const SimulationResult run = simulate_open_loop(config, {{0.1, 0.1}, {0.2, 0.2}, {0, 0}, {0, 0}});
  REQUIRE(run.columns.applied);
  CHECK(run.samples[0].tau_right_applied == 0.0);
  CHECK(run.samples[1].tau_right_applied == 0.1);
  CHECK(run.samples[2].tau_right_applied == 0.2);
  CHECK(run.samples[3].tau_right_applied == 0.0);
  const double a = 0.1 / (10.0 * 0.075) * 2;  // 0.1 N·m on each wheel
  CHECK(run.samples[1].v == 0.0);              // nothing arrived in [t_0, t_1)
  CHECK(run.samples[2].v == doctest::Approx(a * 0.4).epsilon(1e-12));
  CHECK(run.samples[3].v == doctest::Approx(3 * a * 0.4).epsilon(1e-12));
}

TEST_CASE("the motor lag follows the exact first-order step response, for any time constant") {
  for (double T : {0.5, 0.05, 0.004, 0.0001}) {  // the last ones far below h / 2.8
    CAPTURE(T);
    Config config = quiet();
    config.plant.actuator.time_constant = T;
    const SimulationResult run = simulate_open_loop(config, step_torques(6, {0.15, 0.05}));
    for (int k = 0; k < 6; ++k) {
      CAPTURE(k);
      const double t = k * 0.4, decay = std::exp(-t / T);
      CHECK(run.samples[k].tau_right_applied == doctest::Approx(0.15 * (1 - decay)).epsilon(1e-12));
      CHECK(run.samples[k].tau_left_applied == doctest::Approx(0.05 * (1 - decay)).epsilon(1e-12));
      CHECK(std::isfinite(run.samples[k].v));
    }
    // v' = a·(1 − e^(−t/T)) reads q at each RK4 stage's time: v is Simpson's rule of it over
    // each plant step (h = 0.04 s), bounded whatever T; for a slow lag, the exact integral.
    const double a = 0.2 / (10.0 * 0.075), h = 0.04;
    const auto f = [&](double t) { return 1 - std::exp(-t / T); };
    double simpson = 0;
    for (int i = 0; i < 50; ++i) simpson += a * h / 6 * (f(i * h) + 4 * f(i * h + h / 2) + f(i * h + h));
    CHECK(run.samples[5].v == doctest::Approx(simpson).epsilon(1e-12));
    if (T >= 0.5) CHECK(run.samples[5].v == doctest::Approx(a * (2.0 - T * (1 - std::exp(-2.0 / T)))).epsilon(1e-7));
  }
}

TEST_CASE("sensing noise is seeded, drawn only for the channels with a sigma, and leaves the score alone") {
  Config config;
  use_kind(config, ControllerKind::kanayama);
  config.trajectory.duration = 20;
  config.plant.sensing.position_noise = 0.01;
  const Weights gains = *controller_info(ControllerKind::kanayama).defaults;
  const SimulationResult a = simulate(config, gains), b = simulate(config, gains);
  CHECK(same_bytes(a.samples, b.samples));
  for (const Sample& s : a.samples) {
    CHECK(s.theta_meas == s.theta);  // no heading σ: the channel is the state's
    CHECK(s.v_meas == s.v);
  }
  config.plant.sensing.seed = 2;
  const SimulationResult c = simulate(config, gains);
  CHECK(c.samples[3].x_meas != a.samples[3].x_meas);
  // The cost is the real state's: row k's c(k) from its own real columns.
  const Sample& s = c.samples[10];
  CHECK(s.cost >= s.e_x * s.e_x + s.e_y * s.e_y + s.e_theta * s.e_theta);
}

TEST_CASE("the same plant gives the same numbers on any thread count, online") {
  Config config;
  config.trajectory.duration = 8;
  config.pso.particles = 8;
  config.pso.iterations = 3;
  config.tuning.warmup_iterations = 5;
  config.plant.sensing.position_noise = 0.01;
  config.plant.sensing.latency = 0.08;
  config.plant.actuator.time_constant = 0.05;
  config.plant.mass = 12;
  TuningOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const TuningResult a = tune(config, {}, one), b = tune(config, {}, two);
  CHECK(same_bytes(a.samples, b.samples));
  CHECK(a.columns.measured);
  CHECK(a.columns.applied);
}

TEST_CASE("every plant field is validated, naming the field, the value and the rule") {
  Config config;
  config.plant.mass = -1;
  CHECK(first_error(config).find("plant.robot.mass: plant.robot.mass must be greater than 0") == 0);
  config = Config{};
  config.plant.sensing.latency = 0.05;  // the plant's step is 0.04 s
  CHECK(first_error(config).rfind("plant.sensing.latency: plant.sensing.latency must be a multiple of the "
                                  "plant's step sample_time / plant.substeps (0.04", 0) == 0);
  config.plant.substeps = 20;  // now 0.02 s: 0.05 is still off the grid, 0.06 is on it
  config.plant.sensing.latency = 0.06;
  CHECK(first_error(config).empty());
  config = Config{};
  config.plant.actuator.time_constant = 11;
  CHECK(first_error(config) ==
        "plant.actuator.time_constant: plant.actuator.time_constant must be between 0 and 10, got 11");
  config = Config{};
  config.plant.sensing.heading_noise = 2;
  CHECK(first_error(config).rfind("plant.sensing.heading_noise:", 0) == 0);
  config = Config{};
  config.plant.mujoco.timestep = 0.003;  // 0.4 / 0.003 is not whole
  CHECK(first_error(config).rfind("plant.mujoco.timestep: plant.mujoco.timestep must divide sample_time", 0) == 0);
  config.plant.mujoco.timestep = 0.00005;
  CHECK(first_error(config).rfind("plant.mujoco.timestep: plant.mujoco.timestep must be at least", 0) == 0);
  config = Config{};
  config.plant.engine = PlantEngine::mujoco;
  config.plant.mujoco.wheel_mass = 6;  // two of them outweigh the 10 kg robot
  CHECK(first_error(config).rfind("plant.mujoco.wheel_mass:", 0) == 0);
  config.plant.mujoco.wheel_mass = 0.05;
  config.plant.actuator.latency = 0.0015;  // on the 1 ms grid of MuJoCo? no
  CHECK(first_error(config).rfind("plant.actuator.latency: plant.actuator.latency must be a multiple of "
                                  "plant.mujoco.timestep (0.001", 0) == 0);
}

TEST_CASE("every kind and both tuning modes run on engine mujoco, the tuner still predicting with the model") {
  for (ControllerKind kind : {ControllerKind::cdnc, ControllerKind::kanayama, ControllerKind::ramsete,
                              ControllerKind::mpc}) {
    for (TuningMode mode : {TuningMode::online, TuningMode::offline}) {
      if (kind == ControllerKind::mpc && mode == TuningMode::online) continue;
      CAPTURE(to_string(kind));
      CAPTURE(to_string(mode));
      Config config = default_config(kind);
      config.tuning.mode = mode;
      config.trajectory.duration = 4;
      config.pso.particles = 4;
      config.pso.iterations = 2;
      config.tuning.warmup_iterations = 4;
      config.tuning.horizon = 5;
      config.plant.engine = PlantEngine::mujoco;
      config.plant.mujoco.timestep = 0.004;
      const TuningResult mujoco = tune(config);
      CHECK(mujoco.outcome == Outcome::completed);
      CHECK(mujoco.samples.size() == 10);
      REQUIRE(mujoco.warnings.size() == 1);  // the disturbance, not applied
      CHECK(mujoco.warnings[0].field == "disturbance.amplitude");
      // The real robot is MuJoCo's, not the model's: the same search drives it elsewhere.
      config.plant.engine = PlantEngine::model;
      const TuningResult model = tune(config);
      CHECK(mujoco.samples.back().x != model.samples.back().x);
      if (mode == TuningMode::offline) {
        // Offline, the swarm scores its episodes on the model: the same weights either way.
        CHECK(mujoco.weights == model.weights);
      }
    }
  }
}
