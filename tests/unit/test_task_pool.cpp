// TaskPool: every index exactly once, from one caller or several at once, and a tuning result
// that does not depend on sharing the pool.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

#include "cdnc/tuning/task_pool.hpp"
#include "cdnc/tuning/tuning.hpp"

using namespace cdnc;

TEST_CASE("TaskPool runs every index exactly once, for one caller and for several at once") {
  for (int threads : {1, 2, 4}) {
    CAPTURE(threads);
    TaskPool pool(threads);
    CHECK(pool.threads() == threads);
    constexpr int kCallers = 3;
    std::vector<std::thread> callers;
    std::vector<int> bad(kCallers, 0);
    for (int c = 0; c < kCallers; ++c) {
      callers.emplace_back([&, c] {
        for (int round = 0; round < 2000; ++round) {
          const int count = 1 + (round * 7 + c) % 29;
          std::vector<std::atomic<int>> hits(count);
          pool.run(count, [&](int i) { hits[i].fetch_add(1); });
          for (auto& h : hits) bad[c] += h.load() != 1;
        }
      });
    }
    for (auto& t : callers) t.join();
    for (int c = 0; c < kCallers; ++c) CHECK(bad[c] == 0);
  }
}

TEST_CASE("every index runs exactly once per fork, for any thread count and any count") {
  // More threads than this machine has cores, so that some workers are often not scheduled
  // and their blocks are taken by others.
  for (int threads : {1, 2, 3, 5}) {
    CAPTURE(threads);
    TaskPool pool(threads);
    std::vector<std::atomic<int>> hits(64);
    for (int fork = 0; fork < 3000; ++fork) {
      const int count = fork % 41;
      for (auto& h : hits) h.store(0, std::memory_order_relaxed);
      std::atomic<int> calls{0};
      pool.run(count, [&](int i) {
        hits[i].fetch_add(1, std::memory_order_relaxed);
        calls.fetch_add(1, std::memory_order_relaxed);
      });
      // run() has returned: every task is done and visible here.
      bool once = calls.load() == count;
      for (int i = 0; i < 64; ++i) once = once && hits[i].load() == (i < count ? 1 : 0);
      if (!once) {
        CAPTURE(fork);
        CAPTURE(count);
        FAIL("an index ran twice, never, or after run() returned");
      }
    }
  }
}

TEST_CASE("a fork's results are those of a sequential loop") {
  TaskPool pool(4);
  std::vector<double> out(20), expected(20);
  for (int i = 0; i < 20; ++i) expected[i] = i * 0.5 + 1;
  for (int fork = 0; fork < 500; ++fork) {
    std::fill(out.begin(), out.end(), 0.0);
    pool.run(20, [&](int i) { out[i] = i * 0.5 + 1; });
    REQUIRE(out == expected);
  }
}

TEST_CASE("a tuning run gives the same result on its own pool and on a pool shared with others") {
  Config config;
  config.trajectory.duration = 4.0;
  config.pso.particles = 9;
  config.pso.iterations = 4;
  config.tuning.warmup_iterations = 8;
  const TuningResult alone = tune(config, {}, {.threads = 1});

  // 3 runs on a pool of 3: each computes alone; on 5: two workers help whichever run is open.
  for (int threads : {3, 5}) {
    CAPTURE(threads);
    TaskPool pool(threads);
    std::vector<TuningResult> shared(3);
    std::vector<std::thread> runs;
    for (int r = 0; r < 3; ++r) {
      runs.emplace_back([&, r] {
        Config c = config;
        if (r == 2) c.pso.seed = 7;  // an unlike job in the pool at the same time
        shared[r] = tune(c, {}, {.pool = &pool});
      });
    }
    for (auto& t : runs) t.join();
    for (int r = 0; r < 2; ++r) {
      CAPTURE(r);
      CHECK(shared[r].mse == alone.mse);
      CHECK(shared[r].weights == alone.weights);
      CHECK(shared[r].substeps == alone.substeps);
      CHECK(shared[r].samples.size() == alone.samples.size());
    }
    CHECK(shared[2].weights != alone.weights);
    // Alone on the shared pool, a run has every thread and the same result.
    CHECK(tune(config, {}, {.pool = &pool}).weights == alone.weights);
  }
  CHECK(alone.substeps > 0);
}
