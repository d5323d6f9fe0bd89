#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cdnc/tuning/swarm.hpp"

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
  CHECK(swarm.dimensions() == kWeightCount);
  CHECK((swarm.velocity == 0).all());
  for (int step = 0; step < 50; ++step) {
    std::vector<double> fitness(swarm.size());
    for (int p = 0; p < swarm.size(); ++p) fitness[p] = swarm.position(0, p) * swarm.position(0, p);
    update_bests(swarm, fitness);
    move_swarm(swarm, pso, random);
    for (int p = 0; p < swarm.size(); ++p) {
      for (int d = 0; d < kWeightCount; ++d) {
        CAPTURE(step);
        CHECK(swarm.position(d, p) >= pso.lower[d]);
        CHECK(swarm.position(d, p) <= pso.upper[d]);
        CHECK(std::abs(swarm.velocity(d, p)) <= pso.velocity_clamp * (pso.upper[d] - pso.lower[d]) + 1e-15);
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
    for (int p = 0; p < swarm.size(); ++p) fitness[p] = sphere(Swarm::weights_of(swarm.position, p));
    update_bests(swarm, fitness);
    CHECK(swarm.global_best_fitness() <= previous);  // never increases
    previous = swarm.global_best_fitness();
    move_swarm(swarm, pso, random);
  }
  CHECK(previous < 1e-3);
}

TEST_CASE("the vectorised move is eqs. 22–23 coordinate by coordinate, clamps included") {
  PsoParams pso;
  pso.particles = 5;
  pso.velocity_clamp = 0.05;  // tight, so that some velocities clamp
  Random random(9);
  Swarm swarm = make_swarm(pso, random);
  for (int p = 0; p < 5; ++p) swarm.best_position.col(p) = swarm.position.col((p + 2) % 5);
  swarm.best = 3;
  std::vector<double> draws;
  Random by_hand = random;
  draw_move(5, swarm.dimensions(), random, draws);
  for (int p = 0; p < 5; ++p) {  // drawn r1, r2 by dimension, laid out r1 … then r2 …
    for (int d = 0; d < swarm.dimensions(); ++d) {
      const double r1 = by_hand.uniform(), r2 = by_hand.uniform();
      CHECK(draws[static_cast<std::size_t>(2 * p * swarm.dimensions() + d)] == r1);
      CHECK(draws[static_cast<std::size_t>(2 * p * swarm.dimensions() + swarm.dimensions() + d)] == r2);
    }
  }
  const Swarm before = swarm;
  move_swarm(swarm, pso, draws);
  bool clamped = false;
  for (int p = 0; p < 5; ++p) {
    for (int d = 0; d < swarm.dimensions(); ++d) {
      const int dims = swarm.dimensions();
      const double r1 = draws[2 * p * dims + d], r2 = draws[2 * p * dims + dims + d];
      const double v_max = pso.velocity_clamp * (pso.upper[d] - pso.lower[d]);
      const double y = before.position(d, p);
      const double free = pso.inertia * before.velocity(d, p) + pso.c1 * r1 * (before.best_position(d, p) - y) +
                          pso.c2 * r2 * (before.best_position(d, 3) - y);
      const double v = std::clamp(free, -v_max, v_max);
      clamped |= v != free;
      CHECK(swarm.velocity(d, p) == v);
      CHECK(swarm.position(d, p) == std::clamp(y + v, pso.lower[d], pso.upper[d]));
    }
  }
  CHECK(clamped);
}

TEST_CASE("scatter keeps the personal bests and the kept particle") {
  PsoParams pso;
  Random random(3);
  Swarm swarm = make_swarm(pso, random);
  const Swarm::Matrix bests = swarm.best_position;
  const Weights kept = Swarm::weights_of(swarm.position, 4);
  scatter_swarm(swarm, pso, random, 4);
  CHECK((swarm.best_position == bests).all());
  CHECK(Swarm::weights_of(swarm.position, 4) == kept);
  CHECK(!(Swarm::weights_of(swarm.position, 5) == Swarm::weights_of(bests, 5)));
}

TEST_CASE("scatter from draws made apart: the positions of drawing in place, the kept particle untouched") {
  PsoParams pso;
  pso.particles = 4;
  pso.lower = {0, -1, 2};
  pso.upper = {2, 3, 2};  // a dimension of zero width stays at its bound
  Random random(9);
  Swarm swarm = make_swarm(pso, random);
  swarm.velocity.setConstant(0.5);
  const Weights kept = Swarm::weights_of(swarm.position, 1);
  Random drawing(3), by_hand(3);
  std::vector<double> draws;
  draw_scatter(swarm.size(), swarm.dimensions(), drawing, draws);
  CHECK(draws.size() == 9);  // 3 particles × 3 dimensions
  scatter_swarm(swarm, pso, draws, 1);
  for (int p = 0; p < swarm.size(); ++p) {
    for (int d = 0; d < swarm.dimensions(); ++d) {
      const double position = swarm.position(d, p);
      const double velocity = swarm.velocity(d, p);
      if (p == 1) {
        CHECK(position == kept[d]);
        CHECK(velocity == 0.5);
      } else {
        const double expected = pso.lower[d] + by_hand.uniform() * (pso.upper[d] - pso.lower[d]);
        CHECK(position == expected);
        CHECK(velocity == 0.0);
      }
    }
  }
  CHECK(drawing.next() == by_hand.next());  // the same number of draws
}

TEST_CASE("swarm spread: fitness over the personal bests, diversity in box widths, by hand") {
  PsoParams pso;
  pso.particles = 3;
  pso.lower = {0, -1};
  pso.upper = {2, 3};  // widths 2 and 4
  Random random(1);
  Swarm swarm = make_swarm(pso, random);
  swarm.position.resize(2, 3);
  swarm.position << 1, 2, 1,  // column p is particle p
                    1, 1, 3;
  swarm.best_fitness = {0.5, 0.25, 2.0};
  pick_global_best(swarm);
  swarm.best_position.col(1) << 1, 1;  // the global best sits on particle 0's position
  const SwarmSpread spread = swarm_spread(swarm, pso);
  CHECK(spread.best == 0.25);
  CHECK(spread.mean == doctest::Approx((0.5 + 0.25 + 2.0) / 3));
  CHECK(spread.worst == 2.0);
  // particle 0: 0; particle 1: sqrt((0.5² + 0²) / 2); particle 2: sqrt((0² + 0.5²) / 2)
  CHECK(spread.diversity == doctest::Approx(2 * std::sqrt(0.125) / 3));

  SUBCASE("an unscored or diverged personal best makes mean and worst infinite, not the best") {
    swarm.best_fitness[2] = std::numeric_limits<double>::infinity();
    const SwarmSpread s = swarm_spread(swarm, pso);
    CHECK(s.best == 0.25);
    CHECK(std::isinf(s.mean));
    CHECK(std::isinf(s.worst));
  }
  SUBCASE("a dimension of zero width adds nothing") {
    pso.upper[1] = pso.lower[1];
    CHECK(swarm_spread(swarm, pso).diversity == doctest::Approx(std::sqrt(0.125) / 3));
  }
  SUBCASE("a uniform swarm spreads about 0.4 box widths around its best, a collapsed one 0") {
    PsoParams wide;
    wide.particles = 400;
    Random r(3);
    Swarm uniform = make_swarm(wide, r);
    uniform.best_fitness.assign(400, 1.0);
    pick_global_best(uniform);
    const double d = swarm_spread(uniform, wide).diversity;
    CHECK(d > 0.3);
    CHECK(d < 0.6);
    uniform.position.colwise() = uniform.best_position.col(uniform.best);
    CHECK(swarm_spread(uniform, wide).diversity == 0.0);
  }
}
