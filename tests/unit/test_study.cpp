#include <doctest/doctest.h>

#include <cmath>
#include <set>

#include "cdnc/study/study.hpp"

using namespace cdnc;

namespace {

//! A textbook-gain Kanayama study over every field (a short run so the test stays quick).
Study small_study(int trials = 24) {
  Study study;
  study.base = default_config(ControllerKind::kanayama);
  study.base.trajectory.duration = 20;
  study.weights = *controller_info(ControllerKind::kanayama).defaults;
  study.trials = trials;
  study.seed = 7;
  study.variations = {
      {StudyField::robot_mass, Distribution::uniform, {7, 13}},
      {StudyField::robot_inertia, Distribution::normal, {0.34, 0.1}},
      {StudyField::initial_pose_theta, Distribution::choice, {-0.5, 0, 0.5}},
      {StudyField::disturbance_amplitude, Distribution::uniform, {0, 0.05}},
  };
  return study;
}

std::vector<TrialResult> run_all(const Study& study, StudyOptions options) {
  std::vector<TrialResult> out;
  run_study(study, options, [&](const TrialResult& t) { out.push_back(t); });
  return out;
}

bool same(const TrialResult& a, const TrialResult& b) {
  return a.trial == b.trial && a.values == b.values && a.outcome == b.outcome && a.failed == b.failed &&
         a.metrics.mse == b.metrics.mse && a.metrics.rms_position == b.metrics.rms_position &&
         a.metrics.effort == b.metrics.effort && a.metrics.saturated == b.metrics.saturated;
}

}  // namespace

TEST_CASE("a trial's values depend only on the seed and its index") {
  const Study study = small_study();
  for (int i : {0, 1, 5, 99999}) {
    CAPTURE(i);
    CHECK(draw_trial(study, i) == draw_trial(study, i));
  }
  CHECK(draw_trial(study, 0) != draw_trial(study, 1));
  Study other = study;
  other.seed = 8;
  CHECK(draw_trial(study, 3) != draw_trial(other, 3));
  // Adding trials changes no existing trial's values.
  Study more = study;
  more.trials = 1000;
  CHECK(draw_trial(study, 10) == draw_trial(more, 10));
}

TEST_CASE("draws respect their distributions") {
  const Study study = small_study();
  std::set<double> thetas;
  double mass_low = 1e9, mass_high = -1e9;
  for (int i = 0; i < 2000; ++i) {
    const auto v = draw_trial(study, i);
    REQUIRE(v.size() == 4);
    CHECK(v[0] >= 7);
    CHECK(v[0] <= 13);
    mass_low = std::min(mass_low, v[0]);
    mass_high = std::max(mass_high, v[0]);
    CHECK(v[1] > 0);
    thetas.insert(v[2]);
    CHECK(v[3] >= 0);
    CHECK(v[3] <= 0.05);
  }
  CHECK(thetas == std::set<double>{-0.5, 0, 0.5});
  CHECK(mass_low < 7.1);
  CHECK(mass_high > 12.9);
}

TEST_CASE("a normal draw outside the field's range is drawn again, deterministically") {
  Study study = small_study();
  // Mean at the edge of robot.mass's range (> 0): about half the raw draws are invalid.
  study.variations = {{StudyField::robot_mass, Distribution::normal, {1e-9, 1.0}}};
  double total = 0;
  for (int i = 0; i < 4000; ++i) {
    const double mass = draw_trial(study, i)[0];
    CHECK(mass > 0);
    CHECK(draw_trial(study, i)[0] == mass);
    total += mass;
  }
  // Redrawn (a half-normal, mean sqrt(2/π) ≈ 0.798), not clamped to the edge (mean ≈ 0.4).
  CHECK(total / 4000 == doctest::Approx(0.798).epsilon(0.05));
}

TEST_CASE("results are the same for any thread count and any sharding") {
  const Study study = small_study();
  const auto whole = run_all(study, {.threads = 1});
  REQUIRE(whole.size() == 24);
  for (int i = 0; i < 24; ++i) CHECK(whole[i].trial == i);
  for (int threads : {2, 3}) {
    CAPTURE(threads);
    const auto again = run_all(study, {.threads = threads});
    REQUIRE(again.size() == whole.size());
    for (std::size_t i = 0; i < whole.size(); ++i) CHECK(same(again[i], whole[i]));
  }
  for (int shards : {2, 5, 30}) {
    CAPTURE(shards);
    std::vector<TrialResult> merged(whole.size());
    int seen = 0;
    for (int shard = 0; shard < shards; ++shard) {
      int previous = -1;
      for (const TrialResult& t : run_all(study, {.threads = 2, .shard = shard, .shards = shards})) {
        CHECK(t.trial % shards == shard);
        CHECK(t.trial > previous);
        previous = t.trial;
        merged[t.trial] = t;
        ++seen;
      }
    }
    REQUIRE(seen == 24);
    for (std::size_t i = 0; i < whole.size(); ++i) CHECK(same(merged[i], whole[i]));
  }
  // And the same as one trial run alone.
  CHECK(same(run_trial(study, 13), whole[13]));
}

TEST_CASE("robot.mass and robot.inertia vary the real plant, not the controller") {
  Config config = default_config(ControllerKind::kanayama);
  config.trajectory.duration = 40;
  const Weights gains = *controller_info(ControllerKind::kanayama).defaults;
  const RunGrid grid = make_run_grid(config);
  // The plant override equal to the base: bit for bit the plain run.
  const SimulationResult plain = simulate(config, gains);
  const SimulationResult same_plant = simulate(config, grid, gains, config.robot);
  CHECK(plain.mse == same_plant.mse);
  CHECK(plain.samples.back().x == same_plant.samples.back().x);

  Study study;
  study.base = config;
  study.weights = gains;
  study.trials = 1;
  study.variations = {{StudyField::robot_inertia, Distribution::choice, {0.34 * 0.6}}};
  const TrialResult trial = run_trial(study, 0);
  // A controller that knew the lighter yaw (its inversion updated too) does something else.
  Config informed = config;
  informed.robot.inertia = 0.34 * 0.6;
  const SimulationResult knows = simulate(informed, gains);
  RobotParams lighter = config.robot;
  lighter.inertia = 0.34 * 0.6;
  const SimulationResult mismatch = simulate(config, grid, gains, lighter);
  CHECK(trial.metrics.mse == mismatch.mse);
  CHECK(trial.metrics.mse != knows.mse);
  CHECK(trial.metrics.mse != plain.mse);
}

TEST_CASE("a trial fails when it diverges or a metric exceeds its limit") {
  Study study = small_study(6);
  study.failure = {{metric_index("mse"), 0.0}};
  for (const TrialResult& t : run_all(study, {.threads = 2})) CHECK(t.failed);
  study.failure = {{metric_index("mse"), 1e9}};
  for (const TrialResult& t : run_all(study, {.threads = 2})) CHECK(!t.failed);
  study.failure.clear();
  study.variations = {{StudyField::controller_torque_limit, Distribution::choice, {1e6}}};
  study.weights = Weights{1, 4, 2, 1e5, 1e5};  // wild gains with no actuator limit: blows up
  const TrialResult wild = run_trial(study, 0);
  if (wild.outcome == Outcome::diverged) CHECK(wild.failed);
}

TEST_CASE("tuned trials tune with the base's settings and keep the plant mismatch") {
  Study study = small_study(3);
  study.tune = true;
  study.base.trajectory.duration = 4;
  study.base.tuning.mode = TuningMode::offline;
  study.base.pso.particles = 4;
  study.base.pso.iterations = 2;
  const auto one = run_all(study, {.threads = 1});
  const auto two = run_all(study, {.threads = 2});
  REQUIRE(one.size() == 3);
  for (std::size_t i = 0; i < one.size(); ++i) CHECK(same(one[i], two[i]));
  CHECK(one[0].metrics.mse != one[1].metrics.mse);
}

TEST_CASE("the study is validated in one place, naming the field") {
  auto message = [](const Study& s) -> std::pair<std::string, std::string> {
    try {
      validate(s);
    } catch (const ConfigError& e) {
      return {e.field(), e.what()};
    }
    return {"", ""};
  };
  CHECK(message(small_study()).first.empty());
  Study s = small_study();
  s.trials = 0;
  CHECK(message(s) == std::pair<std::string, std::string>{"trials", "trials must be between 1 and 100000, got 0"});
  s = small_study();
  s.variations[2].field = StudyField::robot_mass;
  CHECK(message(s).first == "variations[2].field");
  CHECK(message(s).second == "variations[2].field: robot.mass is already varied by variations[0]");
  s = small_study();
  s.variations[0].parameters = {-1, 3};
  CHECK(message(s).first == "variations[0].uniform");
  CHECK(message(s).second.find("low -1 is outside robot.mass's range (greater than 0 and at most 1000000)") !=
        std::string::npos);
  s = small_study();
  s.variations[0].parameters = {3, 2};
  CHECK(message(s).second == "variations[0].uniform: low 3 must be at most high 2");
  s = small_study();
  s.variations[1].parameters = {0.34, -1};
  CHECK(message(s).first == "variations[1].normal");
  s = small_study();
  s.variations[2].parameters = {};
  CHECK(message(s).first == "variations[2].choice");
  s = small_study();
  s.weights = Weights{1, 2, 3};
  CHECK(message(s) == std::pair<std::string, std::string>{
                          "weights", "weights must have 5 values for controller.kind kanayama, got 3"});
  s = small_study();
  s.base.pso.particles = 0;
  CHECK(message(s).first == "base.pso.particles");
  CHECK(message(s).second.rfind("base.pso.particles must be", 0) == 0);
  s = small_study();
  s.failure = {{0, std::nan("")}};
  CHECK(message(s).first == "failure.mse");
  s = small_study(100000);
  s.tune = true;
  s.base.trajectory.duration = 120;  // 3.3e7 substeps a default online tuning: 3.3e12 in all
  CHECK(message(s).first == "trials");
  CHECK(message(s).second.find("the cap is") != std::string::npos);
}

TEST_CASE("percentiles interpolate between closest ranks") {
  const std::vector<double> x = {1, 2, 3, 4};
  CHECK(percentile(x, 0.0) == 1);
  CHECK(percentile(x, 1.0) == 4);
  CHECK(percentile(x, 0.5) == doctest::Approx(2.5));
  CHECK(percentile(x, 0.05) == doctest::Approx(1.15));   // h = 3 · 0.05 = 0.15
  CHECK(percentile(x, 0.95) == doctest::Approx(3.85));
  CHECK(percentile({7}, 0.95) == 7);
}

TEST_CASE("spearman uses average ranks for ties") {
  CHECK(average_ranks({10, 20, 20, 30}) == std::vector<double>{1, 2.5, 2.5, 4});
  CHECK(average_ranks({3, 1, 2}) == std::vector<double>{3, 1, 2});
  CHECK(*spearman({1, 2, 3, 4}, {1, 3, 2, 4}) == doctest::Approx(0.8));  // 1 − 6·2 / (4·15)
  CHECK(*spearman({1, 2, 3, 4}, {40, 30, 20, 10}) == doctest::Approx(-1));
  CHECK(*spearman({1, 2, 3, 4}, {1, 10, 100, 1000}) == doctest::Approx(1));  // monotone, not linear
  CHECK(*spearman({1, 2, 2, 3}, {1, 2, 3, 4}) == doctest::Approx(4.5 / std::sqrt(22.5)));
  CHECK(!spearman({1, 1, 1}, {1, 2, 3}));
  CHECK(!spearman({1}, {1}));
}

TEST_CASE("the summary's figures, by hand") {
  std::vector<TrialRecord> records(4);
  const double mse[] = {4, 1, 3, 2};
  for (int i = 0; i < 4; ++i) {
    records[i].trial = i;
    records[i].values = {static_cast<double>(i)};
    records[i].failed = i == 0;
    records[i].metrics[0] = mse[i];
    if (i != 2) records[i].metrics[1] = 0.5;  // one null
  }
  const StudySummary s = summarize({"robot.mass"}, records);
  CHECK(s.trials == 4);
  CHECK(s.failed == 1);
  CHECK(s.metrics[0].count == 4);
  CHECK(s.metrics[0].mean == doctest::Approx(2.5));
  CHECK(s.metrics[0].sd == doctest::Approx(std::sqrt(5.0 / 3)));  // sample sd, n − 1
  CHECK(s.metrics[0].min == 1);
  CHECK(s.metrics[0].max == 4);
  CHECK(s.metrics[0].p50 == doctest::Approx(2.5));
  CHECK(s.metrics[0].p5 == doctest::Approx(1.15));
  CHECK(s.metrics[1].count == 3);
  CHECK(s.metrics[1].sd == 0);
  CHECK(s.metrics[2].count == 0);
  // values 0,1,2,3 against mse 4,1,3,2: ranks 1..4 vs 4,1,3,2 → Σd² = 9+1+0+4 = 14 → 1 − 84/60.
  CHECK(*s.spearman[0][0] == doctest::Approx(-0.4));
  CHECK(!s.spearman[0][1]);  // constant metric
}
