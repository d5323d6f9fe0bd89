// controller.kind mpc as a kind of the product (issue 20): the catalogue, the configuration's
// checks, simulate and tune with it, a comparison's mpc entry, and the online predictions the
// other kinds record. The solver itself is test_mpc.cpp's.
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "cdnc/controllers/controller.hpp"
#include "cdnc/io/json.hpp"
#include "cdnc/controllers/mpc.hpp"
#include "cdnc/tuning/tuning.hpp"
#include "same_bits.hpp"

using namespace cdnc;
using cdnc::testing::same_bits;

namespace {

std::string field_of_error(const Config& config, void (*check)(const Config&)) {
  try {
    check(config);
  } catch (const ConfigError& e) {
    return e.field() + ": " + e.what();
  }
  return "accepted";
}

//! A short offline tuning of the MPC weights (20 samples, 5 particles, 3 iterations).
Config small_mpc() {
  Config c = default_config(ControllerKind::mpc);
  c.trajectory.duration = 8;
  c.pso.particles = 5;
  c.pso.iterations = 3;
  c.tuning.horizon = 8;
  return c;
}

}  // namespace

TEST_CASE("mpc kind: its catalogue row is MpcParams' defaults and BASELINES.md's box") {
  const ControllerInfo& info = controller_info(ControllerKind::mpc);
  CHECK(std::string(to_string(ControllerKind::mpc)) == "mpc");
  CHECK(kControllerKinds.back() == ControllerKind::mpc);
  REQUIRE(info.defaults);
  CHECK(*info.defaults == mpc_weights(MpcParams{}));
  CHECK(info.lower == Weights{0, 0, 0, 0, 0});
  CHECK(info.upper == Weights{1000, 1000, 1000, 100, 10000});
  const Config c = default_config(ControllerKind::mpc);
  CHECK(c.tuning.mode == TuningMode::offline);  // the one mode it can be tuned in
  CHECK(c.pso.upper == info.upper);
  const MpcSettings defaults;
  CHECK(defaults.discount == MpcParams{}.discount);
  CHECK(defaults.max_iterations == MpcParams{}.max_iterations);
  CHECK(defaults.tolerance == MpcParams{}.tolerance);
}

TEST_CASE("mpc kind: controller.mpc is validated with the configuration, online tuning refused") {
  Config c = default_config(ControllerKind::mpc);
  c.controller.mpc.discount = 0;
  CHECK(field_of_error(c, validate) ==
        "controller.mpc.discount: controller.mpc.discount must be greater than 0 and at most 1, got 0");
  c = default_config(ControllerKind::mpc);
  c.controller.mpc.max_iterations = 1001;
  CHECK(field_of_error(c, validate) ==
        "controller.mpc.max_iterations: controller.mpc.max_iterations must be between 1 and 1000, got 1001");
  c = default_config(ControllerKind::mpc);
  c.controller.mpc.tolerance = 1;
  CHECK(field_of_error(c, validate).rfind("controller.mpc.tolerance: ", 0) == 0);

  c = default_config(ControllerKind::mpc);
  c.tuning.mode = TuningMode::online;
  CHECK_NOTHROW(validate(c));  // simulate needs no tuning mode
  CHECK(field_of_error(c, validate_for_tuning).rfind("tuning.mode: tuning.mode must be offline for controller.kind mpc", 0) == 0);
  CHECK_THROWS_AS(tune(c), ConfigError);
  CHECK_NOTHROW(validate_for_comparison(c));  // a comparison runs it untuned
  CHECK_NOTHROW(validate_for_tuning(default_config(ControllerKind::mpc)));
  // The widest box, q_T's, is inside what pso.upper accepts.
  c = default_config(ControllerKind::mpc);
  c.pso.upper[4] = 10001;
  CHECK(field_of_error(c, validate).rfind("pso.upper[4]: ", 0) == 0);
  // PSO searches inside the weights' boxes only (q_w at most 100).
  c = default_config(ControllerKind::mpc);
  c.pso.upper[3] = 200;
  CHECK(field_of_error(c, validate) == "pso.upper[3]: q_w's upper bound (pso.upper[3]) must be between 0 and 100, got 200");
}

TEST_CASE("mpc kind: the work model counts the O(H^3) solve, and validate() caps it") {
  Config c = default_config(ControllerKind::mpc);
  CHECK_NOTHROW(validate(c));
  const double at_20 = mpc_work(c);
  c.tuning.horizon = 40;
  // Twice the horizon: more than twice the work (the cubic term), at most eight times.
  CHECK(mpc_work(c) > 2.5 * at_20);
  CHECK(mpc_work(c) <= 8.0 * at_20);
  c.tuning.horizon = 1000;
  CHECK(field_of_error(c, validate).rfind("tuning.horizon: the MPC would do the work of ", 0) == 0);
  c = default_config(ControllerKind::mpc);
  c.trajectory.duration = 40000.0;  // 100 000 samples at the default horizon
  CHECK(field_of_error(c, validate).rfind("tuning.horizon: ", 0) == 0);
  CHECK(mpc_work(default_config(ControllerKind::kanayama)) == 0);
}

TEST_CASE("mpc kind: the law dispatch and the kernels refuse it rather than run another law") {
  Config c = default_config(ControllerKind::mpc);
  ControllerMemory memory;
  CHECK_THROWS_AS(requested_torques(c, mpc_weights(MpcParams{}), ControlInput{}, memory), std::logic_error);
  const RunGrid grid = make_run_grid(c);
  CHECK_THROWS_AS(episode_cost(c, grid, mpc_weights(MpcParams{}), INFINITY), std::logic_error);
}

TEST_CASE("mpc kind: simulate runs simulate_mpc with the weights and controller.mpc, plans kept") {
  Config c;
  use_kind(c, ControllerKind::mpc);
  c.trajectory.duration = 20;
  c.controller.mpc.max_iterations = 7;
  const Weights weights{30, 10, 1, 1, 50};
  const SimulationResult run = simulate(c, weights);
  MpcParams params = mpc_params(weights);
  params.max_iterations = 7;
  const MpcRunResult direct = simulate_mpc(c, params);
  REQUIRE(run.samples.size() == direct.run.samples.size());
  CHECK(std::memcmp(run.samples.data(), direct.run.samples.data(), run.samples.size() * sizeof(Sample)) == 0);
  REQUIRE(run.plans.size() == run.samples.size());
  for (const MpcPlan& plan : run.plans) CHECK(plan.iterations <= 7);
  CHECK(run.plans[3].t == doctest::Approx(3 * c.sample_time));
  CHECK(run.mse == direct.run.mse);
  CHECK_THROWS_AS(simulate(c, Weights{1, 2, 3, 4}), ConfigError);
}

TEST_CASE("mpc kind: offline tuning by MPC episodes is the same for any thread count, the best run's plans kept") {
  const Config c = small_mpc();
  const TuningResult one = tune(c, {}, {.threads = 1});
  CHECK(one.kind == ControllerKind::mpc);
  CHECK(one.outcome == Outcome::completed);
  REQUIRE(one.weights.size() == 5);
  for (int d = 0; d < 5; ++d) {
    CHECK(one.weights[d] >= c.pso.lower[d]);
    CHECK(one.weights[d] <= c.pso.upper[d]);
  }
  REQUIRE(one.iterations.size() == 3);
  for (std::size_t i = 1; i < one.iterations.size(); ++i) {
    CHECK(one.iterations[i].best_mse <= one.iterations[i - 1].best_mse);
  }
  CHECK(one.iterations.back().best_mse == one.mse);  // the reported run is the best's
  CHECK(one.plans.size() == one.samples.size());
  CHECK(one.plans.front().torques.size() == 8);
  CHECK(one.predictions.empty());
  CHECK(one.substeps > 0);
  CHECK(same_bits(one, tune(c, {}, {.threads = 2})));
  CHECK(same_bits(one, tune(c, {}, {.threads = 3})));
  // The tuned weights are the run's: simulating them gives the same rows.
  const SimulationResult again = simulate(c, one.weights);
  CHECK(std::memcmp(again.samples.data(), one.samples.data(), again.samples.size() * sizeof(Sample)) == 0);
}

TEST_CASE("mpc kind: the observer sees each sample's plan before its row; cancelling stops") {
  const Config c = small_mpc();
  int plans = 0, rows = 0;
  bool in_order = true;
  TuningObserver observer;
  observer.on_plan = [&](const MpcPlan& plan, double seconds) {
    in_order = in_order && plans == rows && seconds >= 0 && plan.torques.size() == 8;
    ++plans;
  };
  observer.on_sample = [&](const Sample&, double progress) {
    ++rows;
    in_order = in_order && progress <= 1;
  };
  const TuningResult r = tune(c, observer, {.threads = 2});
  CHECK(in_order);
  CHECK(plans == 20);
  CHECK(rows == 20);
  std::atomic<bool> cancel{true};
  CHECK(tune(c, {}, {.threads = 2, .cancel = &cancel}).outcome == Outcome::cancelled);
}

TEST_CASE("mpc kind: an online comparison runs MPC with its default weights, offline it tunes") {
  Config c = small_mpc();
  c.tuning.mode = TuningMode::online;
  const TuningResult entry = run_comparison_entry(c);
  CHECK(entry.kind == ControllerKind::mpc);
  CHECK(entry.mode == TuningMode::online);
  CHECK(entry.weights == *controller_info(ControllerKind::mpc).defaults);
  CHECK(entry.iterations.empty());
  const SimulationResult plain = simulate(c, entry.weights);
  CHECK(entry.mse == plain.mse);
  CHECK(entry.plans.size() == plain.plans.size());
  c.tuning.mode = TuningMode::offline;
  CHECK(same_bits(run_comparison_entry(c, {}, {.threads = 2}), tune(c, {}, {.threads = 1})));
}

TEST_CASE("online tuning records the global best's predicted horizon at each sample") {
  for (ControllerKind kind : {ControllerKind::cdnc, ControllerKind::kanayama, ControllerKind::ramsete}) {
    CAPTURE(to_string(kind));
    Config c = default_config(kind);
    c.trajectory.duration = 8;
    c.pso.particles = 6;
    c.pso.iterations = 4;
    c.tuning.horizon = 5;
    c.tuning.warmup_iterations = 8;
    int calls = 0;
    bool shaped = true;
    TuningObserver observer;
    observer.on_prediction = [&](double t, const PlanPoint*, int count) {
      shaped = shaped && count == 5 && t == doctest::Approx(calls * c.sample_time);
      ++calls;
    };
    const TuningResult r = tune(c, observer, {.threads = 2});
    CHECK(shaped);
    CHECK(calls == 20);
    CHECK(r.prediction_horizon == 5);
    REQUIRE(r.predictions.size() == 20 * 5);
    // The first predicted position is where the applied torques take the robot without the
    // disturbance: the real plant is there within what the disturbance (0.01 m/s) moves it.
    for (std::size_t k = 0; k + 1 < r.samples.size(); ++k) {
      CHECK(std::hypot(r.predictions[k * 5].x - r.samples[k + 1].x,
                       r.predictions[k * 5].y - r.samples[k + 1].y) < 0.01);
    }
    CHECK(same_bits(r, tune(c, {}, {.threads = 1})));
    const auto doc = io::result_to_json(r);
    REQUIRE(doc["predictions"].size() == 20);
    CHECK(doc["predictions"][0].size() == 5);
    CHECK(doc["predictions"][0][0].size() == 2);
  }
}

TEST_CASE("mpc kind in JSON: controller.mpc read and written, plans and weights in the output") {
  const Config c = io::config_from_json(io::parse_document(
      R"({"controller": {"kind": "mpc", "mpc": {"discount": 0.9, "max_iterations": 12, "tolerance": 1e-6}}})"));
  CHECK(c.controller.mpc.discount == 0.9);
  CHECK(c.controller.mpc.max_iterations == 12);
  CHECK(c.controller.mpc.tolerance == 1e-6);
  CHECK(io::config_to_json(c)["controller"]["mpc"]["max_iterations"] == 12);
  CHECK(io::config_to_json(io::config_from_json(io::config_to_json(c))) == io::config_to_json(c));
  auto error = [](const char* text) {
    try {
      io::config_from_json(io::parse_document(text));
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  CHECK(error(R"({"controller": {"mpc": {"discount": 2}}})") == "controller.mpc.discount");
  CHECK(error(R"({"controller": {"mpc": {"max_iterations": 1.5}}})") == "controller.mpc.max_iterations");
  CHECK(error(R"({"controller": {"mpc": {"gamma": 1}}})") == "controller.mpc.gamma");

  const auto request = io::simulate_request_from_json(
      io::parse_document(R"({"controller": {"kind": "mpc"}, "trajectory": {"duration": 4}})"));
  REQUIRE(request.weights);
  CHECK(*request.weights == mpc_weights(MpcParams{}));
  const auto doc = io::result_to_json(request, simulate(request));
  CHECK(doc["weights"] == io::json{40, 20, 0, 1, 0});
  REQUIRE(doc["plans"].size() == 10);
  const auto& plan = doc["plans"][2];
  CHECK(plan["t"] == doctest::Approx(0.8));
  CHECK(plan["torques"].size() == 20);
  CHECK(plan["path"].size() == 20);
  CHECK(plan["objective"].is_number());
  CHECK(plan["iterations"].is_number_integer());
  // Other kinds name their weights too, and have no plans.
  const auto k = io::simulate_request_from_json(io::parse_document(R"({"controller": {"kind": "kanayama"}})"));
  const auto kdoc = io::result_to_json(k, simulate(k));
  CHECK(kdoc["weights"] == io::json{1, 4, 2, 2.5, 2.5});
  CHECK_FALSE(kdoc.contains("plans"));
}
