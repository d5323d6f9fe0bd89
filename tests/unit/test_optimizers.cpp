// tuning.optimizer cmaes, xnes and sade (pagmo2) beside the swarm: determinism across thread
// counts and SIMD paths, the budget rule, validation naming the field, PSO unchanged, and the
// comparison's summary (core/src/tuning/pagmo_search.cpp, optimizer_study.cpp).
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "cdnc/io/json.hpp"
#include "cdnc/io/optimizers_json.hpp"
#include "cdnc/kernels/simd.hpp"
#include "cdnc/tuning/optimizer_study.hpp"
#include "cdnc/tuning/tuning.hpp"
#include "same_bits.hpp"

using namespace cdnc;
using cdnc::testing::same_bits;

namespace {

constexpr OptimizerKind kPagmo[] = {OptimizerKind::cmaes, OptimizerKind::xnes, OptimizerKind::sade};

Config small(TuningMode mode, OptimizerKind optimizer) {
  Config c;
  c.trajectory.duration = 4;  // 10 samples
  c.pso.particles = 8;
  c.pso.iterations = 5;
  c.tuning.mode = mode;
  c.tuning.horizon = 5;
  c.tuning.warmup_iterations = 10;
  c.tuning.optimizer = optimizer;
  c.tuning.cmaes.population = 8;
  c.tuning.xnes.population = 8;
  c.tuning.sade.population = 8;
  return c;
}

std::vector<std::string> fields_of(const Config& c) {
  std::vector<std::string> fields;
  for (const FieldError& e : validation_errors(c)) fields.push_back(e.field);
  return fields;
}

bool has_field(const Config& c, const std::string& field) {
  for (const std::string& f : fields_of(c)) {
    if (f == field) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("every pagmo optimiser gives the same bits for any thread count and SIMD path") {
  for (TuningMode mode : {TuningMode::offline, TuningMode::online}) {
    for (OptimizerKind optimizer : kPagmo) {
      for (std::uint64_t seed : {1u, 7u}) {
        Config c = small(mode, optimizer);
        c.pso.seed = seed;
        CAPTURE(to_string(mode));
        CAPTURE(to_string(optimizer));
        CAPTURE(seed);
        TuningOptions one, two, scalar;
        one.threads = 1;
        two.threads = 2;
        scalar.threads = 2;
        scalar.simd = SimdPath::scalar;
        const TuningResult a = tune(c, {}, one);
        const TuningResult b = tune(c, {}, two);
        const TuningResult s = tune(c, {}, scalar);
        CHECK(a.optimizer == optimizer);
        CHECK(a.outcome == Outcome::completed);
        CHECK(same_bits(a, b));
        CHECK(same_bits(a, s));
        CHECK(a.evaluations == b.evaluations);
        CHECK(a.weights == b.weights);
        // Another seed is another run.
        Config other = c;
        other.pso.seed = seed + 100;
        CHECK_FALSE(tune(other, {}, one).weights == a.weights);
      }
    }
  }
}

TEST_CASE("the budget: the initial population, then whole generations of new candidates") {
  for (OptimizerKind optimizer : kPagmo) {
    CAPTURE(to_string(optimizer));
    Config c = small(TuningMode::offline, optimizer);
    // pso.particles × pso.iterations = 40 → five generations of 8, after the 8 of the start.
    TuningResult r = tune(c);
    CHECK(r.evaluations == 8 + 40);
    CHECK(r.lone_evaluations == 0);  // the default variants draw a generation before scoring it
    REQUIRE(r.iterations.size() == 5);
    CHECK(r.iterations.front().evaluations == 16);
    CHECK(r.iterations.back().evaluations == 48);
    // An explicit budget that is no multiple of the population: whole generations only.
    c.tuning.evaluations = 30;
    r = tune(c);
    CHECK(r.evaluations == 8 + 24);
    CHECK(r.iterations.size() == 3);

    // Online: sample 0 scores the population, then pso.particles × warmup_iterations; every
    // later sample rescores the population and the incumbent, then spends the budget.
    Config online = small(TuningMode::online, optimizer);
    const TuningResult o = tune(online);
    REQUIRE(o.iterations.size() == 10);
    CHECK(o.iterations[0].evaluations == 8 + 80);
    CHECK(o.iterations[1].evaluations - o.iterations[0].evaluations == 9 + 40);
    CHECK(o.evaluations == 8 + 80 + 9 * (9 + 40));
    CHECK(o.swarm.size() == 10);
  }
}

TEST_CASE("pso counts its evaluations and takes tuning.evaluations as whole iterations") {
  for (TuningMode mode : {TuningMode::offline, TuningMode::online}) {
    CAPTURE(to_string(mode));
    Config c = small(mode, OptimizerKind::pso);
    const TuningResult plain = tune(c);
    if (mode == TuningMode::offline) {
      CHECK(plain.evaluations == 8 * (5 + 1));
    } else {
      CHECK(plain.evaluations == 8 * (10 + 1) + 9 * 8 * (5 + 1));
    }
    // The same budget said explicitly is the same run, bit for bit.
    Config explicit_budget = c;
    explicit_budget.tuning.evaluations = 40;
    CHECK(same_bits(plain, tune(explicit_budget)));
    // 44 evaluations are 5 whole iterations of 8 particles.
    explicit_budget.tuning.evaluations = 44;
    CHECK(same_bits(plain, tune(explicit_budget)));
  }
}

TEST_CASE("the optimisers' settings are validated, each message naming its field") {
  Config c;
  c.tuning.cmaes.population = 4;
  c.tuning.cmaes.sigma0 = 0;
  c.tuning.cmaes.cc = 2;
  c.tuning.xnes.population = 3;
  c.tuning.xnes.eta_b = 0;
  c.tuning.sade.population = 6;
  c.tuning.sade.variant = 19;
  c.tuning.sade.variant_adptv = 3;
  for (const char* field : {"tuning.cmaes.population", "tuning.cmaes.sigma0", "tuning.cmaes.cc",
                            "tuning.xnes.population", "tuning.xnes.eta_b", "tuning.sade.population",
                            "tuning.sade.variant", "tuning.sade.variant_adptv"}) {
    CAPTURE(field);
    CHECK(has_field(c, field));
  }
  CHECK_THROWS_WITH_AS(validate(c), doctest::Contains("tuning.cmaes.population must be between 5 and 1000, got 4"),
                       ConfigError);

  Config budget;
  budget.tuning.optimizer = OptimizerKind::cmaes;
  budget.tuning.evaluations = 19;  // less than one generation of 20
  CHECK_THROWS_WITH_AS(validate(budget), doctest::Contains("tuning.evaluations"), ConfigError);
  budget.tuning.evaluations = 20;
  CHECK_NOTHROW(validate(budget));
  budget.tuning.evaluations = -1;
  CHECK(has_field(budget, "tuning.evaluations"));

  Config automatic;  // −1 is pagmo's automatic value
  automatic.tuning.cmaes.cc = -1;
  automatic.tuning.xnes.sigma0 = -1;
  CHECK(fields_of(automatic).empty());

  // Kind mpc (off line, as it is always tuned) takes every optimiser: its episodes are the
  // batch's fitness (pagmo_tuning.cpp).
  Config mpc = default_config(ControllerKind::mpc);
  mpc.tuning.optimizer = OptimizerKind::sade;
  CHECK(fields_of(mpc).empty());
}

TEST_CASE("kind mpc off line: each pagmo optimiser scores MPC episodes in batches, the same bits on 1 and 2 threads") {
  for (OptimizerKind optimizer : kPagmo) {
    CAPTURE(to_string(optimizer));
    Config c = default_config(ControllerKind::mpc);
    c.trajectory.duration = 4;  // 10 samples
    c.pso.particles = 8;
    c.pso.iterations = 2;  // 16 evaluations: two generations of 8
    c.tuning.optimizer = optimizer;
    c.tuning.cmaes.population = 8;
    c.tuning.xnes.population = 8;
    c.tuning.sade.population = 8;
    TuningOptions one, two;
    one.threads = 1;
    two.threads = 2;
    const TuningResult a = tune(c, {}, one);
    const TuningResult b = tune(c, {}, two);
    CHECK(a.outcome == Outcome::completed);
    CHECK(a.evaluations == 8 + 16);
    CHECK(a.iterations.size() == 2);
    CHECK(a.swarm.size() == 2);
    CHECK(a.samples.size() == 10);
    CHECK_FALSE(a.plans.empty());  // the closed-loop MPC run of the incumbent, with its plans
    CHECK(a.weights == b.weights);
    CHECK(same_bits(a, b));
    // The result's weights are the search's incumbent, the best of every episode scored.
    CHECK(a.weights == a.swarm.back().best_weights);
  }
}

TEST_CASE("the optimiser and its settings are read from and written to JSON") {
  const Config c = io::config_from_json(io::parse_document(
      R"({"tuning": {"optimizer": "cmaes", "evaluations": 400, "cmaes": {"population": 12, "sigma0": 0.2}}})"));
  CHECK(c.tuning.optimizer == OptimizerKind::cmaes);
  CHECK(c.tuning.evaluations == 400);
  CHECK(c.tuning.cmaes.population == 12);
  CHECK(c.tuning.cmaes.sigma0 == 0.2);
  const io::json written = io::config_to_json(c);
  CHECK(written["tuning"]["optimizer"] == "cmaes");
  CHECK(written["tuning"]["cmaes"]["population"] == 12);
  CHECK(io::config_from_json(written).tuning.cmaes.sigma0 == 0.2);
  try {
    (void)io::config_from_json(io::parse_document(R"({"tuning": {"optimizer": "nelder_mead"}})"));
    FAIL("an unknown optimiser was accepted");
  } catch (const ConfigError& e) {
    CHECK(e.field() == "tuning.optimizer");
    CHECK(std::string(e.what()).find("\"pso\", \"cmaes\", \"xnes\", \"sade\"") != std::string::npos);
  }
  try {
    (void)io::config_from_json(io::parse_document(R"({"tuning": {"cmaes": {"popsize": 12}}})"));
    FAIL("an unknown field was accepted");
  } catch (const ConfigError& e) {
    CHECK(e.field() == "tuning.cmaes.popsize");
  }
}

TEST_CASE("a pagmo result reports its optimiser and evaluations; a pso result's JSON is unchanged") {
  const TuningResult pso = tune(small(TuningMode::offline, OptimizerKind::pso));
  const io::json p = io::result_to_json(pso);
  CHECK_FALSE(p.contains("optimizer"));
  CHECK_FALSE(p.contains("evaluations"));
  CHECK_FALSE(p["iterations"].contains("evaluations"));
  const TuningResult cmaes = tune(small(TuningMode::offline, OptimizerKind::cmaes));
  const io::json j = io::result_to_json(cmaes);
  CHECK(j["optimizer"] == "cmaes");
  CHECK(j["evaluations"] == 48);
  CHECK(j["iterations"]["evaluations"].size() == j["iterations"]["best_mse"].size());
}

TEST_CASE("quartiles interpolate between order statistics and sort +inf last") {
  const Quartiles q = quartiles({4, 1, 3, 2, 5});
  CHECK(q.q1 == 2);
  CHECK(q.median == 3);
  CHECK(q.q3 == 4);
  const Quartiles even = quartiles({1, 2, 3, 4});
  CHECK(even.q1 == doctest::Approx(1.75));
  CHECK(even.median == doctest::Approx(2.5));
  const double inf = std::numeric_limits<double>::infinity();
  const Quartiles diverged = quartiles({1, inf, 2, inf, inf});
  CHECK(diverged.q1 == 2);
  CHECK(std::isinf(diverged.median));
  CHECK(std::isnan(quartiles({}).median));
}

TEST_CASE("the comparison's summary: a common grid, best so far at each point, runs read back from lines") {
  OptimizerRun a;
  a.optimizer = OptimizerKind::pso;
  a.seed = 1;
  a.mse = 0.3;
  a.evaluations = 60;
  a.seconds = 2;
  a.curve_evaluations = {20, 40, 60};
  a.curve_value = {3, 2, 0.3};
  OptimizerRun b = a;
  b.seed = 2;
  b.mse = 0.5;
  b.curve_value = {4, 1, 0.5};
  OptimizerRun c = a;
  c.optimizer = OptimizerKind::cmaes;
  c.curve_evaluations = {30, 90};
  c.curve_value = {5, 0.2};
  c.mse = 0.2;
  c.evaluations = 90;
  c.seconds = 3;
  const OptimizerStudySummary s = summarise_optimizer_runs({a, b, c});
  REQUIRE(s.grid.size() == static_cast<std::size_t>(kCurvePoints));
  CHECK(s.grid.front() == 20);
  CHECK(s.grid.back() == 90);
  REQUIRE(s.optimizers.size() == 2);
  CHECK(s.optimizers[0].optimizer == OptimizerKind::pso);
  CHECK(s.optimizers[0].runs == 2);
  CHECK(s.optimizers[0].mse.median == doctest::Approx(0.4));
  CHECK(s.optimizers[0].evaluations_per_second.median == doctest::Approx(30));
  CHECK(s.optimizers[0].final_mse == std::vector<double>{0.3, 0.5});
  CHECK(s.optimizers[0].curve.front().median == doctest::Approx(3.5));  // at 20: 3 and 4
  CHECK(s.optimizers[0].curve.back().median == doctest::Approx(0.4));
  CHECK(std::isinf(s.optimizers[1].curve.front().median));  // cmaes has no record before 30
  CHECK(s.optimizers[1].curve.back().median == doctest::Approx(0.2));

  std::string lines;
  for (const OptimizerRun& run : {a, b, c}) lines += io::optimizer_run_to_json(run).dump() + "\n\n";
  const std::vector<OptimizerRun> back = io::optimizer_runs_from_lines(lines);
  REQUIRE(back.size() == 3);
  CHECK(io::optimizer_summary_to_json(summarise_optimizer_runs(back)) == io::optimizer_summary_to_json(s));
  CHECK_THROWS_WITH_AS(io::optimizer_runs_from_lines("{\"optimizer\": \"pso\"}\n"), doctest::Contains("line 1"),
                       ConfigError);
}

TEST_CASE("seed and optimiser lists") {
  CHECK(io::seeds_from_list("1-3,7", "--seeds") == std::vector<std::uint64_t>{1, 2, 3, 7});
  CHECK_THROWS_WITH_AS(io::seeds_from_list("3-1", "--seeds"), doctest::Contains("--seeds"), ConfigError);
  CHECK_THROWS_WITH_AS(io::seeds_from_list("x", "--seeds"), doctest::Contains("--seeds"), ConfigError);
  CHECK(io::optimizers_from_list("sade,pso", "--optimizers") ==
        std::vector<OptimizerKind>{OptimizerKind::sade, OptimizerKind::pso});
  CHECK_THROWS_WITH_AS(io::optimizers_from_list("pso,bfgs", "--optimizers"), doctest::Contains("--optimizers"),
                       ConfigError);
  CHECK_THROWS_WITH_AS(io::optimizers_from_list("pso,pso", "--optimizers"), doctest::Contains("twice"), ConfigError);
}
