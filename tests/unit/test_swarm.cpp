#include <doctest/doctest.h>

#include <cmath>

#include "cdnc/swarm.hpp"

using namespace cdnc;

TEST_CASE("random numbers are reproducible and uniform from 0 (closed) to 1 (open)") {
  Random a(42), b(42), c(43);
  for (int i = 0; i < 1000; ++i) {
    const double x = a.uniform();
    CHECK(x == b.uniform());
    CHECK(x >= 0.0);
    CHECK(x < 1.0);
  }
  CHECK(a.next() != c.next());
}

TEST_CASE("particles start in the box at rest and stay in the box") {
  PsoParams pso;
  Random random(7);
  Swarm swarm = make_swarm(pso, random);
  REQUIRE(swarm.size() == 20);
  for (const Weights& v : swarm.velocity) CHECK(v == Weights(kWeightCount));
  for (int step = 0; step < 50; ++step) {
    std::vector<double> fitness(swarm.size());
    for (int p = 0; p < swarm.size(); ++p) fitness[p] = swarm.position[p][0] * swarm.position[p][0];
    update_bests(swarm, fitness);
    move_swarm(swarm, pso, random);
    for (int p = 0; p < swarm.size(); ++p) {
      for (int d = 0; d < kWeightCount; ++d) {
        CAPTURE(step);
        CHECK(swarm.position[p][d] >= pso.lower[d]);
        CHECK(swarm.position[p][d] <= pso.upper[d]);
        CHECK(std::abs(swarm.velocity[p][d]) <= pso.velocity_clamp * (pso.upper[d] - pso.lower[d]) + 1e-15);
      }
    }
  }
}

TEST_CASE("global best PSO minimises a sphere") {
  PsoParams pso;
  Random random(1);
  Swarm swarm = make_swarm(pso, random);
  auto sphere = [&](const Weights& w) {
    double sum = 0;
    for (int d = 0; d < kWeightCount; ++d) sum += (w[d] - 0.5) * (w[d] - 0.5);
    return sum;
  };
  std::vector<double> fitness(swarm.size());
  double previous = INFINITY;
  for (int iteration = 0; iteration < 200; ++iteration) {
    for (int p = 0; p < swarm.size(); ++p) fitness[p] = sphere(swarm.position[p]);
    update_bests(swarm, fitness);
    CHECK(swarm.global_best_fitness() <= previous);  // never increases
    previous = swarm.global_best_fitness();
    move_swarm(swarm, pso, random);
  }
  CHECK(previous < 1e-3);
}

TEST_CASE("scatter keeps the personal bests and the kept particle") {
  PsoParams pso;
  Random random(3);
  Swarm swarm = make_swarm(pso, random);
  const auto bests = swarm.best_position;
  const Weights kept = swarm.position[4];
  scatter_swarm(swarm, pso, random, 4);
  CHECK(swarm.best_position == bests);
  CHECK(swarm.position[4] == kept);
  CHECK(swarm.position[5] != bests[5]);
}
