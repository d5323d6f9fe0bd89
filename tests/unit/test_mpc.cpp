#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "cdnc/controllers/controller.hpp"
#include "cdnc/controllers/mpc.hpp"

using namespace cdnc;

namespace {

const MpcParams kEq21{1, 1, 1, 1, 0};         // BASELINES.md's weights: ℓ = c(k)
const MpcParams kTight{50, 50, 5, 1, 500};    // issue 20's second row

Config small_horizon_config(int horizon) {
  Config config;
  config.tuning.horizon = horizon;
  return config;
}

std::array<double, 5> as_array(const RobotState& s) { return {s.x, s.y, s.theta, s.v, s.omega}; }

//! One sample of the model from (state, τ) packed as 7 numbers.
std::array<double, 5> advanced(const PredictionModel& model, const std::array<double, 7>& z) {
  RobotState s{z[0], z[1], z[2], z[3], z[4]};
  Heading heading = Heading::of(s.theta);
  model.advance(s, heading, {z[5], z[6]});
  return as_array(s);
}

//! Central differences of the sample map, in the test only.
SampleJacobian finite_difference_jacobian(const PredictionModel& model, const std::array<double, 7>& z) {
  SampleJacobian jac;
  for (int c = 0; c < 7; ++c) {
    const double step = 1e-6 * std::max(1.0, std::abs(z[c]));
    std::array<double, 7> up = z, down = z;
    up[c] += step;
    down[c] -= step;
    const auto fu = advanced(model, up), fd = advanced(model, down);
    for (int r = 0; r < 5; ++r) jac(r, c) = (fu[r] - fd[r]) / (2 * step);
  }
  return jac;
}

bool any_wheel_clamped(const RobotParams& robot, const RobotState& s) {
  const WheelSpeeds w = wheel_speeds(robot, s);
  return std::max(std::abs(w.right), std::abs(w.left)) >= robot.max_wheel_speed - 1e-9;
}

//! Largest |component| of the projected gradient P(U − g) − U at U in the box ±limit.
double projected_gradient_norm(const std::vector<Torques>& u, const Eigen::VectorXd& g, double limit) {
  double worst = 0;
  for (std::size_t j = 0; j < u.size(); ++j) {
    const double r = std::clamp(u[j].right - g[2 * j], -limit, limit) - u[j].right;
    const double l = std::clamp(u[j].left - g[2 * j + 1], -limit, limit) - u[j].left;
    worst = std::max({worst, std::abs(r), std::abs(l)});
  }
  return worst;
}

//! An independent optimiser for the optimality check: projected gradient descent with
//! central-difference gradients and a backtracking line search, from `start`.
double independent_minimum(MpcSolver& solver, const Reference& ref, int k, const RobotState& state,
                           std::vector<Torques> u, double limit, int iterations) {
  auto cost = [&](const std::vector<Torques>& t) { return solver.objective(ref, k, state, t); };
  double best = cost(u);
  const int n = 2 * static_cast<int>(u.size());
  for (int it = 0; it < iterations; ++it) {
    std::vector<double> g(n);
    for (int i = 0; i < n; ++i) {
      auto up = u, down = u;
      double& pu = i % 2 == 0 ? up[i / 2].right : up[i / 2].left;
      double& pd = i % 2 == 0 ? down[i / 2].right : down[i / 2].left;
      pu += 1e-6;
      pd -= 1e-6;
      g[i] = (cost(up) - cost(down)) / 2e-6;
    }
    bool moved = false;
    for (double step = 1; step > 1e-12; step /= 2) {
      auto trial = u;
      for (int i = 0; i < n; ++i) {
        double& p = i % 2 == 0 ? trial[i / 2].right : trial[i / 2].left;
        p = std::clamp(p - step * g[i], -limit, limit);
      }
      const double c = cost(trial);
      if (c < best) {
        best = c;
        u = trial;
        moved = true;
        break;
      }
    }
    if (!moved) break;
  }
  return best;
}

bool same_bits(const MpcPlan& a, const MpcPlan& b) {
  if (a.iterations != b.iterations || a.torques.size() != b.torques.size() ||
      a.path.size() != b.path.size())
    return false;
  if (std::memcmp(&a.objective, &b.objective, sizeof(double)) != 0) return false;
  return std::memcmp(a.torques.data(), b.torques.data(), a.torques.size() * sizeof(Torques)) == 0 &&
         std::memcmp(a.path.data(), b.path.data(), a.path.size() * sizeof(PlanPoint)) == 0;
}

//! States of a closed-loop MPC run on the default configuration, to solve at.
struct Situation {
  Config config;
  RunGrid grid;
  MpcRunResult run;
};

const Situation& default_run() {
  static const Situation s = [] {
    Situation r;
    r.grid = make_run_grid(r.config, r.config.tuning.horizon);
    r.run = simulate_mpc(r.config, MpcParams{});
    return r;
  }();
  return s;
}

RobotState state_of(const Sample& row) { return {row.x, row.y, row.theta, row.v, row.omega}; }

}  // namespace

TEST_CASE("mpc: the sample Jacobian is the derivative of the prediction model") {
  const Config config;
  const PredictionModel model(config.robot, config.sample_time, config.substeps);
  struct Case {
    const char* name;
    std::array<double, 7> z;  // x, y, θ, v, ω, τ_r, τ_l
    bool clamps;
  };
  const std::vector<Case> cases = {
      {"at rest, small torques", {0.2, 0, 0, 0, 0, 0.3, 0.1}, false},
      {"moving and turning", {0.5, -0.3, 1.2, 0.4, 0.8, -0.05, 0.07}, false},
      {"a fast turn (library turn)", {0, 0, -2.0, 0.1, 5.0, 2.0, -2.0}, true},
      {"both wheels at the clamp", {0, 0, 0.3, 0.95, 0.0, 3.0, 3.0}, true},
      {"one wheel at the clamp", {1, 1, 2.0, 0.8, 1.0, 3.0, -0.5}, true},
      {"backwards at the clamp", {1, 1, 2.0, -0.9, -1.0, -3.0, -2.5}, true},
  };
  for (const Case& c : cases) {
    const std::string name = c.name;
    CAPTURE(name);
    RobotState s{c.z[0], c.z[1], c.z[2], c.z[3], c.z[4]};
    Heading heading = Heading::of(s.theta);
    RobotState reference = s;
    Heading reference_heading = heading;
    const SampleJacobian exact = advance_with_jacobian(model, s, heading, {c.z[5], c.z[6]});
    model.advance(reference, reference_heading, {c.z[5], c.z[6]});
    CHECK(std::memcmp(&s, &reference, sizeof s) == 0);  // the model's values, bit for bit
    CHECK(any_wheel_clamped(config.robot, s) == c.clamps);
    const SampleJacobian fd = finite_difference_jacobian(model, c.z);
    for (int r = 0; r < 5; ++r) {
      for (int col = 0; col < 7; ++col) {
        CAPTURE(r);
        CAPTURE(col);
        CHECK(exact(r, col) == doctest::Approx(fd(r, col)).epsilon(1e-6).scale(1e-3));
      }
    }
  }
}

TEST_CASE("mpc: dJ/dU is the derivative of J, also where the box and the wheel clamp are active") {
  const Situation& s = default_run();
  MpcSolver solver(s.config, kTight);
  int clamped_cases = 0, boxed_cases = 0;
  for (int k : {0, 1, 5, 40, 150, 299}) {
    CAPTURE(k);
    const RobotState state = state_of(s.run.run.samples[k]);
    // The run's own plan (bounds active at the start) and one pushed hard forward (clamp).
    std::vector<Torques> forward(solver.horizon(), Torques{3.0, 2.6});
    for (const std::vector<Torques>& u : {s.run.plans[k].torques, forward}) {
      for (const Torques& t : u)
        if (std::abs(t.right) == 3.0 || std::abs(t.left) == 3.0) ++boxed_cases;
      Eigen::VectorXd g;
      const double j = solver.objective(s.grid.reference, k, state, u, &g);
      CHECK(j == solver.objective(s.grid.reference, k, state, u));
      REQUIRE(g.size() == 2 * solver.horizon());
      for (int i = 0; i < g.size(); ++i) {
        CAPTURE(i);
        const double step = 1e-6;
        auto up = u, down = u;
        (i % 2 == 0 ? up[i / 2].right : up[i / 2].left) += step;
        (i % 2 == 0 ? down[i / 2].right : down[i / 2].left) -= step;
        const double fd = (solver.objective(s.grid.reference, k, state, up) -
                           solver.objective(s.grid.reference, k, state, down)) / (2 * step);
        CHECK(g[i] == doctest::Approx(fd).epsilon(1e-5).scale(1e-2 * std::max(1.0, j)));
      }
      // Whether the forward plan's prediction hits the clamp.
      RobotState p = state;
      Heading heading = Heading::of(p.theta);
      const PredictionModel model(s.config.robot, s.config.sample_time, s.config.substeps);
      for (const Torques& t : u) {
        model.advance(p, heading, t);
        if (any_wheel_clamped(s.config.robot, p)) {
          ++clamped_cases;
          break;
        }
      }
    }
  }
  CHECK(clamped_cases >= 6);
  CHECK(boxed_cases > 0);
}

TEST_CASE("mpc: the solver finds a known interior optimum (a reachable reference)") {
  // The reference is the model's own path under torques U* inside the box; with position
  // weights only, J(U*) = 0 and U* is the unique minimiser.
  Config config = small_horizon_config(8);
  const PredictionModel model(config.robot, config.sample_time, config.substeps);
  std::vector<Torques> target;
  for (int j = 0; j < 8; ++j) target.push_back({0.8 * std::sin(0.7 * j) + 0.3, 0.6 * std::cos(0.5 * j)});
  const RobotState start{0.1, -0.2, 0.4, 0.1, 0.0};
  Reference ref = make_reference(config.trajectory, config.robot, config.sample_time, 9);
  RobotState s = start;
  Heading heading = Heading::of(s.theta);
  for (int j = 0; j < 8; ++j) {
    model.advance(s, heading, target[j]);
    ref.x[j + 1] = s.x;
    ref.y[j + 1] = s.y;
  }
  MpcParams params{1, 1, 0, 0, 10};
  params.max_iterations = 100;
  params.tolerance = 1e-14;
  MpcSolver solver(config, params);
  MpcPlan plan;  // empty: starts from zero torques
  solver.solve(ref, 0, start, plan);
  CHECK(plan.objective < 1e-16);
  REQUIRE(plan.torques.size() == 8);
  for (int j = 0; j < 8; ++j) {
    CAPTURE(j);
    CHECK(plan.torques[j].right == doctest::Approx(target[j].right).epsilon(1e-6));
    CHECK(plan.torques[j].left == doctest::Approx(target[j].left).epsilon(1e-6));
    CHECK(plan.path[j].x == doctest::Approx(ref.x[j + 1]).epsilon(1e-9));
  }
  CHECK(plan.iterations < 30);
}

TEST_CASE("mpc: the solver finds a known optimum on the box (a reference out of reach)") {
  // A target far ahead along the robot's heading, no wheel clamp in reach: full torque on both
  // wheels at every sample is optimal (each lowers the along-track error; the cross-track and
  // heading errors stay zero by symmetry).
  Config config = small_horizon_config(5);
  config.robot.max_wheel_speed = 1e6;
  Reference ref = make_reference(config.trajectory, config.robot, config.sample_time, 6);
  for (int i = 0; i < 6; ++i) {
    ref.x[i] = 100;
    ref.y[i] = 0;
    ref.theta[i] = 0;
  }
  MpcSolver solver(config, MpcParams{1, 1, 1, 0, 0});
  MpcPlan plan;
  solver.solve(ref, 0, RobotState{}, plan);
  for (const Torques& t : plan.torques) {
    CHECK(t.right == 3.0);
    CHECK(t.left == 3.0);
  }
  Eigen::VectorXd g;
  solver.objective(ref, 0, RobotState{}, plan.torques, &g);
  CHECK(projected_gradient_norm(plan.torques, g, 3.0) == 0.0);
}

TEST_CASE("mpc: at a solution no feasible descent is left and an independent optimiser finds no lower J") {
  const Situation& s = default_run();
  for (const MpcParams& params : {MpcParams{}, kEq21, kTight}) {
    MpcSolver solver(s.config, params);
    for (int k : {0, 3, 60, 200}) {
      CAPTURE(k);
      CAPTURE(params.q_x);
      const RobotState state = state_of(s.run.run.samples[k]);
      MpcPlan plan;
      plan.torques = k == 0 ? std::vector<Torques>{} : s.run.plans[k - 1].torques;
      shift(plan.torques);
      solver.solve(s.grid.reference, k, state, plan);
      CHECK(plan.iterations <= params.max_iterations);
      for (const Torques& t : plan.torques) {
        CHECK(std::abs(t.right) <= 3.0);
        CHECK(std::abs(t.left) <= 3.0);
      }
      Eigen::VectorXd g;
      const double j = solver.objective(s.grid.reference, k, state, plan.torques, &g);
      CHECK(j == plan.objective);
      // The stopping rule (J falling by less than 1e-8·max(1, J)) leaves a projected gradient of
      // ~1e-3 where J is already within ~1e-10 of its minimum: the solver converges linearly
      // by ~25× an iteration, so running on to tolerance 0 shrinks it to nothing.
      CHECK(projected_gradient_norm(plan.torques, g, 3.0) < 1e-2 * std::max(1.0, j));
      MpcParams exhaustive = params;
      exhaustive.tolerance = 0;
      exhaustive.max_iterations = 1000;
      MpcSolver to_the_end(s.config, exhaustive);
      MpcPlan limit = plan;
      to_the_end.solve(s.grid.reference, k, state, limit);
      CHECK(limit.objective <= plan.objective);
      CHECK(limit.objective >= plan.objective * (1 - 1e-9));
      Eigen::VectorXd g_limit;
      to_the_end.objective(s.grid.reference, k, state, limit.torques, &g_limit);
      CHECK(projected_gradient_norm(limit.torques, g_limit, 3.0) < 1e-5 * std::max(1.0, j));
      const double other = independent_minimum(solver, s.grid.reference, k, state, plan.torques, 3.0, 60);
      CHECK(other >= plan.objective * (1 - 1e-3));
    }
  }
}

TEST_CASE("mpc: solves are deterministic, on any thread") {
  const Situation& s = default_run();
  auto solve_all = [&](std::vector<MpcPlan>& out) {
    MpcSolver solver(s.config, kTight);
    for (int k = 0; k < 40; ++k) {
      MpcPlan plan;
      plan.torques = s.run.plans[k].torques;
      solver.solve(s.grid.reference, k, state_of(s.run.run.samples[k]), plan);
      out.push_back(plan);
    }
  };
  std::vector<MpcPlan> serial, a, b;
  solve_all(serial);
  std::thread ta([&] { solve_all(a); });
  std::thread tb([&] { solve_all(b); });
  ta.join();
  tb.join();
  for (std::size_t i = 0; i < serial.size(); ++i) {
    CHECK(same_bits(serial[i], a[i]));
    CHECK(same_bits(serial[i], b[i]));
  }
  const MpcRunResult again = simulate_mpc(s.config, MpcParams{});
  REQUIRE(again.plans.size() == s.run.plans.size());
  for (std::size_t k = 0; k < again.plans.size(); ++k) CHECK(same_bits(again.plans[k], s.run.plans[k]));
  CHECK(std::memcmp(again.run.samples.data(), s.run.run.samples.data(),
                    again.run.samples.size() * sizeof(Sample)) == 0);
}

TEST_CASE("mpc: a closed-loop run on the default configuration") {
  const Situation& s = default_run();
  const MpcRunResult& r = s.run;
  REQUIRE(r.run.outcome == Outcome::completed);
  REQUIRE(r.run.samples.size() == 300);
  REQUIRE(r.plans.size() == 300);
  CHECK(r.solve_seconds.size() == 300);
  CHECK(r.run.saturated_samples == 0);  // the plan lies in the box
  CHECK(r.run.metrics.mse == r.run.mse);
  // The default weights track the path to about 1.5 cm after the first 10 s (benchmark figures
  // in docs/controllers.md; here with a margin for a test).
  CHECK(r.run.mse < 0.18);
  CHECK(*r.run.metrics.rms_position < 0.02);
  for (int k = 0; k < 300; ++k) {
    CAPTURE(k);
    const MpcPlan& plan = r.plans[k];
    CHECK(plan.t == r.run.samples[k].t);
    REQUIRE(plan.torques.size() == 20);
    REQUIRE(plan.path.size() == 20);
    CHECK(r.run.samples[k].tau_right == plan.torques[0].right);
    CHECK(r.run.samples[k].tau_left == plan.torques[0].left);
    if (k + 1 < 300) {  // the plan's first predicted position is where the robot got to,
      const Sample& next = r.run.samples[k + 1];  // but for the disturbance (≤ 1 cm/s)
      CHECK(std::hypot(plan.path[0].x - next.x, plan.path[0].y - next.y) < 0.01);
    }
  }
}

TEST_CASE("mpc: eq. 21's weights come close to the open-loop floor, tight weights to the path") {
  // Issue 20: the open-loop optimum of the whole run is MSE 0.128; an independent L-BFGS-B MPC
  // measured 0.136 / 12.8 cm with eq. 21's weights and 0.196 / 1.4 cm with the tight ones.
  const MpcRunResult eq21 = simulate_mpc(Config{}, kEq21);
  CHECK(eq21.run.mse > 0.128);
  CHECK(eq21.run.mse < 0.14);
  CHECK(*eq21.run.metrics.rms_position > 0.1);
  const MpcRunResult tight = simulate_mpc(Config{}, kTight);
  CHECK(tight.run.mse < 0.21);
  CHECK(*tight.run.metrics.rms_position < 0.015);
}

TEST_CASE("mpc: the run's hooks see every sample and can cancel") {
  Config config;
  config.trajectory.duration = 8;
  std::atomic<bool> cancel{false};
  int seen = 0;
  MpcRunHooks hooks;
  hooks.cancel = &cancel;
  hooks.on_sample = [&](const Sample& row, const MpcPlan& plan, double seconds) {
    CHECK(plan.t == row.t);
    CHECK(seconds >= 0);
    if (++seen == 5) cancel = true;
  };
  const MpcRunResult r = simulate_mpc(config, MpcParams{}, hooks);
  CHECK(r.run.outcome == Outcome::cancelled);
  CHECK(r.run.samples.size() == 5);
  CHECK(r.plans.size() == 5);
  CHECK(seen == 5);
}

TEST_CASE("mpc: shift drops u_0 and repeats u_{H-1}") {
  std::vector<Torques> u = {{1, 2}, {3, 4}, {5, 6}};
  shift(u);
  REQUIRE(u.size() == 3);
  CHECK(u[0].right == 3);
  CHECK(u[1].left == 6);
  CHECK(u[2].right == 5);
  CHECK(u[2].left == 6);
  std::vector<Torques> one = {{1, 2}};
  shift(one);
  CHECK(one[0].right == 1);
  std::vector<Torques> none;
  shift(none);
  CHECK(none.empty());
}

TEST_CASE("mpc: bad parameters are refused naming the field") {
  auto refused = [](MpcParams p, const char* field, const char* words) {
    CAPTURE(field);
    try {
      validate(p);
      FAIL("accepted");
    } catch (const ConfigError& e) {
      CHECK(e.field() == field);
      CHECK(std::string(e.what()).find(words) != std::string::npos);
    }
  };
  MpcParams p;
  p.discount = 0;
  refused(p, "controller.mpc.discount", "greater than 0 and at most 1, got 0");
  p = {};
  p.discount = 1.5;
  refused(p, "controller.mpc.discount", "1.5");
  p = {};
  p.max_iterations = 0;
  refused(p, "controller.mpc.max_iterations", "between 1 and 1000, got 0");
  p = {};
  p.tolerance = -1;
  refused(p, "controller.mpc.tolerance", "tolerance");
  p = {};
  p.q_w = 101;
  refused(p, "weights[3]", "weights[3] (q_w) must be between 0 and 100, got 101");
  p = {};
  p.q_x = std::nan("");
  refused(p, "weights[0]", "q_x");
  CHECK_THROWS_WITH_AS(mpc_params(Weights{1, 2, 3}), doctest::Contains("5 values"), ConfigError);
  const MpcParams round = mpc_params(mpc_weights(kTight));
  CHECK(round.q_terminal == 500);
  CHECK(round.q_theta == 5);
  Config config;
  config.trajectory.duration = 2;
  CHECK_THROWS_AS(simulate_mpc(config, p), ConfigError);
}

// Figures for docs/controllers.md, not a check: `cdnc_unit_tests -ts='*mpc-figures*' --no-skip`.
// Env CDNC_MPC_WEIGHTS="q_x,q_y,q_θ,q_w,q_T;…" measures those weight sets instead, and
// CDNC_MPC_DISCOUNT sets γ.
TEST_CASE("mpc-figures" * doctest::skip()) {
  std::vector<MpcParams> sets = {MpcParams{}, kEq21, kTight};
  if (const char* env = std::getenv("CDNC_MPC_WEIGHTS")) {
    sets.clear();
    for (const char* p = env; *p;) {
      MpcParams q;
      int used = 0;
      if (std::sscanf(p, "%lf,%lf,%lf,%lf,%lf%n", &q.q_x, &q.q_y, &q.q_theta, &q.q_w, &q.q_terminal, &used) != 5) break;
      sets.push_back(q);
      p += used;
      if (*p == ';') ++p;
    }
  }
  for (TrajectoryKind kind : {TrajectoryKind::paper, TrajectoryKind::circle, TrajectoryKind::figure_eight}) {
    for (const MpcParams& params : sets) {
      Config config;
      config.trajectory.kind = kind;
      MpcParams run_params = params;
      if (const char* g = std::getenv("CDNC_MPC_DISCOUNT")) run_params.discount = std::atof(g);
      const auto start = std::chrono::steady_clock::now();
      const MpcRunResult r = simulate_mpc(config, run_params);
      const std::chrono::duration<double> wall = std::chrono::steady_clock::now() - start;
      std::vector<double> t = r.solve_seconds;
      std::sort(t.begin(), t.end());
      double iterations = 0;
      for (const MpcPlan& p : r.plans) iterations += p.iterations;
      std::printf("%-12s q=(%g,%g,%g,%g,%g) γ %g mse %.4f rms_pos %.3f cm max_pos %.2f cm  median solve %.3f ms"
                  "  p90 %.3f ms  iter/solve %.1f  run wall %.3f s\n",
                  to_string(kind), params.q_x, params.q_y, params.q_theta, params.q_w, params.q_terminal,
                  run_params.discount, r.run.mse, 100 * r.run.metrics.rms_position.value_or(NAN),
                  100 * r.run.metrics.max_position.value_or(NAN), 1e3 * t[t.size() / 2],
                  1e3 * t[t.size() * 9 / 10], iterations / static_cast<double>(r.plans.size()), wall.count());
    }
  }
}
