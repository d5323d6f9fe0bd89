#include <doctest/doctest.h>

#include <atomic>
#include <cstring>
#include <thread>

#include "cdnc/tuning.hpp"

using namespace cdnc;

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

bool same_bits(const TuningResult& a, const TuningResult& b) {
  if (a.samples.size() != b.samples.size() || a.iterations.size() != b.iterations.size()) return false;
  if (std::memcmp(a.samples.data(), b.samples.data(), a.samples.size() * sizeof(Sample)) != 0) return false;
  for (std::size_t i = 0; i < a.iterations.size(); ++i) {
    if (std::memcmp(&a.iterations[i].best_mse, &b.iterations[i].best_mse, sizeof(double)) != 0) return false;
  }
  return a.weights.size() == b.weights.size() &&
         std::memcmp(a.weights.data(), b.weights.data(), a.weights.size() * sizeof(double)) == 0 &&
         std::memcmp(&a.mse, &b.mse, sizeof(double)) == 0;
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
