// The sample loop allocates nothing: a counting global operator new, read between samples.
#include <doctest/doctest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "cdnc/tuning/tuning.hpp"

namespace {
std::atomic<long> allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// The nothrow forms too (std::stable_sort's buffer uses them), so that every new in the binary
// pairs with these deletes: ASan reports a new of its own freed here as a mismatch.
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }

using namespace cdnc;

TEST_CASE("tuning allocates nothing between samples, for every kind and both modes") {
  // Not mpc: it is tuned offline only, and its run keeps a plan (two vectors) per sample.
  for (ControllerKind kind : {ControllerKind::cdnc, ControllerKind::kanayama, ControllerKind::ramsete}) {
    for (TuningMode mode : {TuningMode::online, TuningMode::offline}) {
      Config config = default_config(kind);
      config.trajectory.duration = 8;  // 20 samples
      config.pso.particles = 6;
      config.pso.iterations = 4;
      config.tuning.mode = mode;
      config.tuning.horizon = 5;
      config.tuning.warmup_iterations = 8;
      CAPTURE(to_string(kind));
      CAPTURE(to_string(mode));
      for (int threads : {1, 2}) {
        CAPTURE(threads);
        std::vector<long> at_sample;
        at_sample.reserve(64);
        TuningObserver observer;
        observer.on_sample = [&](const Sample&, double) { at_sample.push_back(allocations.load()); };
        const TuningResult result = tune(config, observer, {.threads = threads});
        REQUIRE(at_sample.size() == 20);
        CHECK(result.outcome == Outcome::completed);
        // From the first sample on, the loop (PSO moves, predictions, the plant) allocates nothing.
        CHECK(at_sample.back() - at_sample.front() == 0);
      }
    }
  }
}

TEST_CASE("simulate allocates only its result") {
  Config config = default_config(ControllerKind::ramsete);
  const RunGrid grid = make_run_grid(config);
  const Weights gains = *controller_info(ControllerKind::ramsete).defaults;
  const long before = allocations.load();
  const SimulationResult run = simulate(config, grid, gains);
  CHECK(run.samples.size() == 300);
  CHECK(allocations.load() - before == 1);  // the rows, reserved once
  const long again = allocations.load();
  CHECK(episode_cost(config, grid, gains, INFINITY) == doctest::Approx(run.mse));
  CHECK(allocations.load() == again);
}
