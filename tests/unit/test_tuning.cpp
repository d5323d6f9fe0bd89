#include <doctest/doctest.h>

#include <array>
#include <atomic>
#include <cstring>
#include <thread>
#include <vector>

#include "cdnc/tuning/tuning.hpp"
#include "same_bits.hpp"

using namespace cdnc;
using cdnc::testing::same_bits;

namespace {

Config small(TuningMode mode) {
  Config c;
  c.trajectory.duration = 8;  // 20 samples
  c.pso.particles = 7;
  c.pso.iterations = 4;
  c.tuning.mode = mode;
  c.tuning.horizon = 5;
  c.tuning.warmup_iterations = 10;
  return c;
}

//! MODEL.md's fitness, eq. 21's plain mean over the horizon (the rest of the defaults kept).
void plain_fitness(Config& c) {
  c.tuning.terminal_weight = 0;
  c.tuning.discount = 1;
  c.tuning.first_weight = 1;
  c.tuning.horizon_cost_weights = {1, 1, 1, 1, 1};
}

}  // namespace

TEST_CASE("tuning is bit for bit the same for any thread count and any run") {
  for (TuningMode mode : {TuningMode::online, TuningMode::offline}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      Config config = small(mode);
      config.pso.seed = seed;
      CAPTURE(to_string(mode));
      CAPTURE(seed);
      const TuningResult one = tune(config, {}, {.threads = 1});
      CHECK(same_bits(one, tune(config, {}, {.threads = 2})));
      CHECK(same_bits(one, tune(config, {}, {.threads = 3})));
      CHECK(same_bits(one, tune(config, {}, {.threads = 1})));
    }
  }
}

TEST_CASE("every kind tunes bit for bit the same for any thread count, in both modes") {
  for (ControllerKind kind : {ControllerKind::kanayama, ControllerKind::ramsete}) {
    for (TuningMode mode : {TuningMode::online, TuningMode::offline}) {
      Config config = small(mode);
      use_kind(config, kind);
      CAPTURE(to_string(kind));
      CAPTURE(to_string(mode));
      const TuningResult one = tune(config, {}, {.threads = 1});
      CHECK(one.kind == kind);
      CHECK(one.outcome == Outcome::completed);
      REQUIRE(one.weights.size() == parameter_count(kind));
      for (int d = 0; d < one.weights.size(); ++d) {
        CHECK(one.weights[d] >= config.pso.lower[d]);
        CHECK(one.weights[d] <= config.pso.upper[d]);
      }
      CHECK(one.metrics.mse == one.mse);
      CHECK(same_bits(one, tune(config, {}, {.threads = 2})));
      CHECK(same_bits(one, tune(config, {}, {.threads = 3})));
    }
  }
}

TEST_CASE("an online search big enough for a second thread is bit for bit the same on 1, 2 and 3 threads") {
  // 130 particles × 200 samples × 10 substeps = 260,000 substeps an iteration: past the
  // 250,000 from which a second thread pays (tuning.cpp), so 2 and 3 threads share the search.
  Config config = small(TuningMode::online);
  config.trajectory.duration = 2.4;  // 6 samples
  config.pso.particles = 130;
  config.pso.iterations = 3;
  config.tuning.horizon = 200;
  config.tuning.warmup_iterations = 3;
  const TuningResult one = tune(config, {}, {.threads = 1});
  CHECK(same_bits(one, tune(config, {}, {.threads = 2})));
  CHECK(same_bits(one, tune(config, {}, {.threads = 3})));
}

TEST_CASE("offline tuning of a baseline beats its textbook gains on the default path") {
  Config config = default_config(ControllerKind::kanayama);
  config.tuning.mode = TuningMode::offline;
  config.pso.particles = 10;
  config.pso.iterations = 10;
  const double textbook = simulate(config, *controller_info(ControllerKind::kanayama).defaults).mse;
  const TuningResult tuned = tune(config);
  CHECK(tuned.mse < textbook);
  CHECK(tuned.mse == simulate(config, tuned.weights).mse);
}

TEST_CASE("a different seed gives a different swarm") {
  Config a = small(TuningMode::online);
  Config b = a;
  b.pso.seed = 99;
  CHECK(tune(a).weights != tune(b).weights);
}

TEST_CASE("offline tuning: one never-increasing best MSE per iteration, then the best run") {
  const Config config = small(TuningMode::offline);
  int iterations = 0;
  int samples = 0;
  double last_progress = 0;
  TuningObserver observer;
  observer.on_iteration = [&](const IterationRecord& record, double progress) {
    CHECK(record.iteration == ++iterations);
    CHECK(progress > last_progress);
    last_progress = progress;
  };
  observer.on_sample = [&](const Sample&, double progress) {
    ++samples;
    CHECK(progress > last_progress);
    last_progress = progress;
  };
  const TuningResult result = tune(config, observer);
  CHECK(iterations == 4);
  CHECK(samples == 20);
  CHECK(last_progress == doctest::Approx(1.0));
  REQUIRE(result.iterations.size() == 4);
  for (std::size_t i = 1; i < result.iterations.size(); ++i) {
    CHECK(result.iterations[i].best_mse <= result.iterations[i - 1].best_mse);
  }
  CHECK(result.iterations.back().best_mse == result.mse);  // the reported run is the best one
  CHECK(result.mse == simulate(config, result.weights).mse);
  for (int d = 0; d < kWeightCount; ++d) {
    CHECK(result.weights[d] >= config.pso.lower[d]);
    CHECK(result.weights[d] <= config.pso.upper[d]);
  }
}

TEST_CASE("offline on chaotic runs: best_mse is the swarm's best fitness bit for bit, never rises, and re-simulates exactly") {
  // The default offline runs, seeds 1-20, every kind: chaotic loops that amplified the former
  // scalar/kernel plant difference (~1e-11) into whole units of best_mse. Issue 17's two
  // reported cases are among them (seed 7 with 10 particles, 8 iterations; seed 1 default).
  // Not mpc: its episodes are scalar MPC runs, not the kernels (test_mpc_kind.cpp).
  std::vector<Config> configs;
  for (ControllerKind kind : {ControllerKind::cdnc, ControllerKind::kanayama, ControllerKind::ramsete}) {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      Config config = default_config(kind);
      config.tuning.mode = TuningMode::offline;
      config.pso.seed = seed;
      configs.push_back(config);
    }
  }
  Config issue = default_config(ControllerKind::cdnc);
  issue.tuning.mode = TuningMode::offline;
  issue.pso.particles = 10;
  issue.pso.iterations = 8;
  issue.pso.seed = 7;
  configs.push_back(issue);
  for (const Config& config : configs) {
    CAPTURE(to_string(config.controller.kind));
    CAPTURE(config.pso.seed);
    const TuningResult result = tune(config, {}, {.threads = 1});
    REQUIRE(result.iterations.size() == static_cast<std::size_t>(config.pso.iterations));
    REQUIRE(result.swarm.size() == result.iterations.size());
    for (std::size_t i = 0; i < result.iterations.size(); ++i) {
      CAPTURE(i);
      CHECK(same_bits(result.iterations[i].best_mse, result.swarm[i].best_fitness));
      if (i > 0) CHECK(result.iterations[i].best_mse <= result.iterations[i - 1].best_mse);
    }
    CHECK(same_bits(result.iterations.back().best_mse, result.mse));
    const SimulationResult again = simulate(config, result.weights);
    CHECK(same_bits(again.mse, result.mse));
    CHECK(again.samples.size() == result.samples.size());
  }
}

TEST_CASE("offline with shaped cost_weights: best_mse is the plain MSE of the swarm's best weights") {
  Config config = default_config(ControllerKind::cdnc);
  config.tuning.mode = TuningMode::offline;
  config.tuning.cost_weights = {2, 2, 1, 0.5, 0.5};
  config.pso.iterations = 10;
  const TuningResult result = tune(config, {}, {.threads = 1});
  REQUIRE(result.swarm.size() == result.iterations.size());
  for (std::size_t i = 0; i < result.iterations.size(); ++i) {
    const SimulationResult run = simulate(config, result.swarm[i].best_weights);
    CHECK(same_bits(result.iterations[i].best_mse, run.mse));
  }
  CHECK(same_bits(result.iterations.back().best_mse, result.mse));
}

TEST_CASE("online tuning: one callback and one record per sample") {
  const Config config = small(TuningMode::online);
  int samples = 0;
  TuningObserver observer;
  observer.on_sample = [&](const Sample& s, double progress) {
    CHECK(s.t == doctest::Approx(samples * 0.4));
    ++samples;
    CHECK(progress == doctest::Approx(samples / 20.0));
  };
  observer.on_iteration = [](const IterationRecord&, double) { FAIL("online runs report per sample"); };
  const TuningResult result = tune(config, observer);
  CHECK(samples == 20);
  CHECK(result.samples.size() == 20);
  REQUIRE(result.iterations.size() == 20);
  CHECK(result.iterations[19].iteration == 20);
  CHECK(result.outcome == Outcome::completed);
}

TEST_CASE("swarm series: one record per offline iteration, none for the final run's samples") {
  const Config config = small(TuningMode::offline);
  std::vector<SwarmRecord> seen;
  int iterations = 0;
  TuningObserver observer;
  observer.on_iteration = [&](const IterationRecord&, double) { ++iterations; };
  observer.on_swarm = [&](const SwarmRecord& record) {
    CHECK(record.iteration == iterations);  // right after its iteration
    seen.push_back(record);
  };
  observer.on_sample = [&](const Sample&, double) { CHECK(seen.size() == 4); };
  const TuningResult result = tune(config, observer);
  REQUIRE(result.swarm.size() == 4);
  REQUIRE(seen.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    const SwarmRecord& r = result.swarm[i];
    CAPTURE(i);
    CHECK(r.iteration == static_cast<int>(i) + 1);
    CHECK(r.t == 0.0);
    CHECK(r.best_weights == seen[i].best_weights);
    CHECK(r.best_fitness <= r.mean_fitness);
    CHECK(r.mean_fitness <= r.worst_fitness);
    CHECK(r.diversity >= 0.0);
    CHECK(r.diversity < 1.0);
    if (i > 0) CHECK(r.best_fitness <= result.swarm[i - 1].best_fitness);  // personal bests only improve
  }
  // The best weights at the last iteration drive the reported run; with the unweighted fitness
  // the best fitness is that run's MSE.
  CHECK(result.swarm.back().best_weights == result.weights);
  CHECK(result.swarm.back().best_fitness == doctest::Approx(result.mse).epsilon(1e-12));
}

TEST_CASE("swarm series: one record per online sample, before its sample, at its time") {
  Config config = small(TuningMode::online);
  plain_fitness(config);  // MODEL.md's fitness: the swarm's best is the reported figure
  std::vector<SwarmRecord> seen;
  int samples = 0;
  TuningObserver observer;
  observer.on_swarm = [&](const SwarmRecord& record) {
    CHECK(record.iteration == samples + 1);
    seen.push_back(record);
  };
  observer.on_sample = [&](const Sample& s, double) {
    ++samples;
    REQUIRE(seen.size() == static_cast<std::size_t>(samples));
    CHECK(seen.back().t == s.t);
  };
  const TuningResult result = tune(config, observer);
  REQUIRE(result.swarm.size() == 20);
  for (std::size_t k = 0; k < 20; ++k) {
    const SwarmRecord& r = result.swarm[k];
    CAPTURE(k);
    CHECK(r.best_fitness == result.iterations[k].best_mse);  // unweighted: the same figure
    CHECK(r.best_fitness <= r.mean_fitness);
    CHECK(r.mean_fitness <= r.worst_fitness);
    CHECK(r.best_weights.size() == kWeightCount);
  }
  CHECK(result.swarm.back().best_weights == result.weights);

  SUBCASE("weighted fitness: the swarm's figures are the weighted ones") {
    config.tuning.cost_weights = {10, 10, 10, 1, 1};
    const TuningResult weighted = tune(config);
    REQUIRE(weighted.swarm.size() == 20);
    CHECK(weighted.swarm[5].best_fitness > weighted.iterations[5].best_mse);
  }
  SUBCASE("diversity: rescatter spreads the swarm again at every sample, the plain algorithm lets it gather") {
    config.pso.particles = 20;
    config.pso.iterations = 25;
    config.tuning.warmup_iterations = 25;
    config.tuning.rescatter = true;
    const TuningResult scattered = tune(config);
    config.tuning.rescatter = false;
    const TuningResult plain = tune(config);
    CHECK(scattered.swarm.back().diversity > 1.5 * plain.swarm.back().diversity);
  }
}

TEST_CASE("fitness shaping: each extension changes the search, deterministically, and the reported figure stays eq. 21's") {
  Config config = small(TuningMode::online);
  plain_fitness(config);
  const TuningResult plain = tune(config);
  for (std::size_t k = 0; k < plain.swarm.size(); ++k) CHECK(plain.swarm[k].best_fitness == plain.iterations[k].best_mse);
  struct Shaping {
    const char* name;
    double terminal, discount, first;
    std::array<double, kCostTerms> path;
  };
  const Shaping shapings[] = {
      {"terminal cost", 50.0, 1.0, 1.0, {1, 1, 1, 1, 1}},
      {"discount", 0.0, 0.8, 1.0, {1, 1, 1, 1, 1}},
      {"terminal cost and discount", 200.0, 0.9, 1.0, {1, 1, 1, 1, 1}},
      {"first weight", 0.0, 1.0, 20.0, {1, 1, 1, 1, 1}},
      {"first weight below 1", 0.0, 1.0, 0.25, {1, 1, 1, 1, 1}},
      {"horizon cost weights", 0.0, 1.0, 1.0, {50, 50, 5, 1, 1}},
      {"the default's kind", 500.0, 0.9, 20.0, {50, 50, 5, 1, 1}},
  };
  for (const Shaping& shaping : shapings) {
    CAPTURE(shaping.name);
    config.tuning.terminal_weight = shaping.terminal;
    config.tuning.discount = shaping.discount;
    config.tuning.first_weight = shaping.first;
    config.tuning.horizon_cost_weights = shaping.path;
    const TuningResult shaped = tune(config, {}, {.threads = 1});
    CHECK(same_bits(shaped, tune(config, {}, {.threads = 2})));
    CHECK(same_bits(shaped, tune(config, {}, {.threads = 3})));
    CHECK_FALSE(same_bits(shaped, plain));
    // The swarm's figure is the shaped fitness, the iteration record eq. 21's plain mean of the
    // same weights: they differ.
    int differ = 0;
    for (std::size_t k = 0; k < shaped.swarm.size(); ++k) differ += shaped.swarm[k].best_fitness != shaped.iterations[k].best_mse;
    CHECK(differ > 15);
    // A terminal cost only adds (so the shaped figure is the higher one with γ = 1).
    if (shaping.discount == 1.0 && shaping.first == 1.0 && shaping.path == std::array<double, kCostTerms>{1, 1, 1, 1, 1}) {
      for (std::size_t k = 0; k < shaped.swarm.size(); ++k) CHECK(shaped.swarm[k].best_fitness >= shaped.iterations[k].best_mse);
    }
  }
}

TEST_CASE("online tuning beats doing nothing on the paper path") {
  Config config;
  config.trajectory.duration = 40;
  const double idle = simulate(config, Weights(kWeightCount)).mse;
  const TuningResult tuned = tune(config);
  CHECK(tuned.mse < idle / 5);
}

TEST_CASE("cancellation stops a run between iterations") {
  Config config;  // the full default online run
  std::atomic<bool> cancel{false};
  int samples = 0;
  TuningObserver observer;
  observer.on_sample = [&](const Sample&, double) {
    if (++samples == 3) cancel = true;
  };
  const TuningResult result = tune(config, observer, {.threads = 0, .cancel = &cancel});
  // What shows the stop is the work done, not a wall-clock limit (which failed on a loaded
  // machine and under sanitizers): no sample and no swarm iteration after the third sample.
  CHECK(result.outcome == Outcome::cancelled);
  CHECK(result.samples.size() == 3);
  CHECK(result.iterations.size() <= 3);
}
