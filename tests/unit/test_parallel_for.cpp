// The fork-join pool of the tuner (core/src/parallel_for.hpp, private to the core).
#include <doctest/doctest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "../../core/src/parallel_for.hpp"

using cdnc::detail::ParallelFor;

TEST_CASE("every index runs exactly once per fork, for any thread count and any count") {
  // More threads than this machine has cores, so that some workers are often not scheduled
  // and their blocks are taken by others.
  for (int threads : {1, 2, 3, 5}) {
    CAPTURE(threads);
    ParallelFor pool(threads);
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
  ParallelFor pool(4);
  std::vector<double> out(20), expected(20);
  for (int i = 0; i < 20; ++i) expected[i] = i * 0.5 + 1;
  for (int fork = 0; fork < 500; ++fork) {
    std::fill(out.begin(), out.end(), 0.0);
    pool.run(20, [&](int i) { out[i] = i * 0.5 + 1; });
    REQUIRE(out == expected);
  }
}
