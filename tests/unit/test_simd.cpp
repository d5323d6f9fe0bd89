// The SIMD paths: each lane function against the library, the batch model against one robot,
// and whole tuning runs byte for byte the same on every path this CPU has.
#include <doctest/doctest.h>

#include <array>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "cdnc/plant/prediction.hpp"
#include "cdnc/random.hpp"
#include "cdnc/plant/robot.hpp"
#include "cdnc/plant/simulation.hpp"
#include "cdnc/tuning/swarm.hpp"
#include "cdnc/kernels/simd.hpp"
#include "cdnc/tuning/tuning.hpp"
#include "kernels/horizon_batch.hpp"
#include "kernels/lanes.hpp"
#include "same_bits.hpp"

using namespace cdnc;

//! The kinds the batch kernels run (every kind but mpc, which tune() runs by scalar episodes).
constexpr std::array<ControllerKind, 3> kBatchKinds = {ControllerKind::cdnc, ControllerKind::kanayama,
                                                      ControllerKind::ramsete};
using cdnc::testing::same_bits;

namespace {

std::vector<SimdPath> supported_paths() {
  std::vector<SimdPath> paths;
  for (SimdPath path : kSimdPaths) {
    if (simd_supported(path)) paths.push_back(path);
  }
  return paths;
}

//! Arguments from tiny to huge, both signs.
std::vector<double> sweep() {
  std::vector<double> xs = {0.0, -0.0, 1e-300, 1e-17, 1e-9, 0.3, 0.5, 1.0, 2.0, 17.0, 39.999, 40.0, 41.0, 700.0, 1e300};
  for (double x = 1e-3; x < 60; x *= 1.07) xs.push_back(x);
  const std::size_t positive = xs.size();
  for (std::size_t i = 0; i < positive; ++i) xs.push_back(-xs[i]);
  return xs;
}

}  // namespace

TEST_CASE("the lanes' bipolar sigmoid is tanh(x/2) to within 3e-16, and exactly ±1 far out") {
  for (double x : sweep()) {
    const double lane = lanes::bipolar_sigmoid<1>(lanes::Real<1>{x})[0];
    CAPTURE(x);
    CHECK(std::abs(lane - std::tanh(x / 2)) <= 3e-16);
    if (std::abs(x) >= 80) CHECK(lane == std::copysign(1.0, x));
  }
  CHECK(std::isnan(lanes::bipolar_sigmoid<1>(lanes::Real<1>{std::nan("")})[0]));
  CHECK(lanes::bipolar_sigmoid<1>(lanes::Real<1>{INFINITY})[0] == 1.0);
  CHECK(lanes::bipolar_sigmoid<1>(lanes::Real<1>{-INFINITY})[0] == -1.0);
}

TEST_CASE("the lanes' ceil is std::ceil for every finite double, and e^(−a) is within 2 ulp") {
  for (double x : sweep()) {
    for (double y : {x, x + 0.5, x * 1e10, x * 3e15, std::nextafter(x, 1e308)}) {
      CAPTURE(y);
      CHECK(lanes::ceil<1>(lanes::Real<1>{y})[0] == std::ceil(y));
    }
    const double a = std::min(std::abs(x), 40.0);
    CAPTURE(a);
    CHECK(std::abs(lanes::exp_minus<1>(lanes::Real<1>{a})[0] - std::exp(-a)) <= 4.5e-16 * std::exp(-a));
  }
}

TEST_CASE("the lanes' sin and cos of a wrapped angle are the library's to within 2e-15") {
  double worst = 0;
  for (double x = -3.14159265358979; x <= 3.14159265358980; x += 1e-3) {
    lanes::Real<1> sin, cos;
    lanes::sincos_wrapped<1>(lanes::Real<1>{x}, sin, cos);
    worst = std::max({worst, std::abs(sin[0] - std::sin(x)), std::abs(cos[0] - std::cos(x))});
  }
  CHECK(worst < 2e-15);
  lanes::Real<1> sin, cos;
  lanes::sincos_wrapped<1>(lanes::Real<1>{0.0}, sin, cos);
  const double sin0 = sin[0], cos0 = cos[0];  // doctest cannot hold a vector element by reference
  CHECK(sin0 == 0.0);
  CHECK(cos0 == 1.0);
}

TEST_CASE("every lane of a batch advances exactly as one robot does") {
  const Config config;
  const PredictionModel model(config.robot, config.sample_time, config.substeps);
  for (SimdPath path : supported_paths()) {
    const int lanes = simd_lanes(path);
    CAPTURE(to_string(path));
    // Lane l: its own start and torques; the last pushes a wheel past its limit every substep.
    std::vector<double> state(7 * static_cast<std::size_t>(lanes)), torques(2 * static_cast<std::size_t>(lanes));
    std::vector<RobotState> robots(lanes);
    std::vector<Heading> headings(lanes);
    for (int l = 0; l < lanes; ++l) {
      robots[l] = {0.1 * l, -0.2 * l, 0.7 * l - 1, 0.3 + 0.1 * l, l == lanes - 1 ? 5.0 : -0.4 * l};
      headings[l] = Heading::of(robots[l].theta);
      const double fields[] = {robots[l].x, robots[l].y, robots[l].theta, robots[l].v, robots[l].omega,
                               headings[l].cos, headings[l].sin};
      for (int f = 0; f < 7; ++f) state[f * lanes + l] = fields[f];
      torques[l] = l == lanes - 1 ? 3.0 : 0.5 - 0.3 * l;
      torques[lanes + l] = l == lanes - 1 ? -3.0 : 0.2 * l;
    }
    for (int sample = 0; sample < 30; ++sample) {
      detail::advance_batch(path, model, state.data(), torques.data());
      for (int l = 0; l < lanes; ++l) model.advance(robots[l], headings[l], {torques[l], torques[lanes + l]});
    }
    for (int l = 0; l < lanes; ++l) {
      const double fields[] = {robots[l].x, robots[l].y, robots[l].theta, robots[l].v, robots[l].omega,
                               headings[l].cos, headings[l].sin};
      for (int f = 0; f < 7; ++f) {
        CAPTURE(l);
        CAPTURE(f);
        CHECK(std::memcmp(&state[f * lanes + l], &fields[f], sizeof(double)) == 0);
      }
    }
  }
}

TEST_CASE("a sample judged calm skips its checks without changing a bit, near the wheel limit too") {
  const Config config;
  int substeps = 10;
  SUBCASE("10 substeps: two blocks of five calm substeps") { substeps = 10; }
  SUBCASE("7 substeps: a block, then two single ones") { substeps = 7; }
  const PredictionModel model(config.robot, config.sample_time, substeps);
  const double limit = model.max_wheel_speed;
  Random random(17);
  int calm = 0, checked = 0, calm_near_limit = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    // Wheels anywhere up to the limit, torques from tiny to the actuator's: some samples clamp.
    const double right = (2 * random.uniform() - 1) * limit, left = (2 * random.uniform() - 1) * limit;
    const double scale = std::pow(10.0, -3 * random.uniform());
    const lanes::Real<1> tau_right{(2 * random.uniform() - 1) * 3 * scale}, tau_left{(2 * random.uniform() - 1) * 3 * scale};
    detail::LaneState<1> start;
    start.x[0] = random.uniform();
    start.y[0] = random.uniform();
    start.theta[0] = 6 * random.uniform() - 3;
    start.v[0] = model.half_radius * (right + left);
    start.omega[0] = model.radius_over_track * (right - left);
    start.cos[0] = std::cos(start.theta[0]);
    start.sin[0] = std::sin(start.theta[0]);
    const lanes::Real<1> accel = (tau_right + tau_left) * model.accel_per_torque;
    const lanes::Real<1> alpha = (tau_right - tau_left) * model.alpha_per_torque;
    const bool is_calm = detail::calm_sample<1>(model, start, accel, alpha);
    detail::LaneState<1> fast = start, reference = start;
    detail::advance<1>(model, fast, tau_right, tau_left);
    const double h = model.h;
    detail::checked_substeps<1>(model, reference, accel, alpha, detail::rotation<1>(-(h / 2) * (h / 2) * alpha));
    const double got[] = {fast.x[0], fast.y[0], fast.theta[0], fast.v[0], fast.omega[0], fast.cos[0], fast.sin[0]};
    const double want[] = {reference.x[0], reference.y[0], reference.theta[0], reference.v[0], reference.omega[0],
                           reference.cos[0], reference.sin[0]};
    for (int f = 0; f < 7; ++f) {
      CAPTURE(trial);
      CAPTURE(f);
      CHECK(std::memcmp(&got[f], &want[f], sizeof(double)) == 0);
    }
    const double wheel = std::max(std::abs(fast.v[0] + fast.omega[0] * model.half_track),
                                  std::abs(fast.v[0] - fast.omega[0] * model.half_track)) * model.inv_radius;
    if (is_calm) {
      ++calm;
      calm_near_limit += wheel > 0.95 * limit;
    } else {
      ++checked;
    }
  }
  // Both kinds of sample occur, and calm ones come close to the limit.
  CHECK(calm > 1000);
  CHECK(checked > 1000);
  CHECK(calm_near_limit > 10);
}

TEST_CASE("the real plant stays within 1e-11 of the textbook RK4 stages over a run, disturbance and clamp included") {
  // advance_sample carries cos/sin and turns them by polynomials (plant_lanes.hpp);
  // rk4_substep calls the library at every stage.
  Config config;
  config.disturbance.amplitude = 0.05;
  const RunGrid grid = make_run_grid(config);
  const double h = config.sample_time / config.substeps;
  RobotState textbook = initial_state(config.initial_pose);
  RobotState plant = textbook;
  Heading heading = Heading::of(plant.theta);
  double worst = 0;
  for (int k = 0; k + 1 < grid.samples; ++k) {
    // Torques that swing past the wheel limit now and then.
    const Torques tau{3 * std::sin(0.05 * k), 3 * std::cos(0.07 * k)};
    advance_sample(config.robot, plant, heading, tau, config.sample_time, config.substeps, grid.disturbance, k);
    for (int j = 0; j < config.substeps; ++j) {
      const double* d = grid.disturbance.data() + 3 * (static_cast<std::size_t>(k) * config.substeps + j);
      rk4_substep(config.robot, textbook, tau, h, d[0], d[1], d[2]);
    }
    const double errors[] = {plant.x - textbook.x, plant.y - textbook.y, plant.theta - textbook.theta,
                             plant.v - textbook.v, plant.omega - textbook.omega,
                             heading.cos - std::cos(textbook.theta), heading.sin - std::sin(textbook.theta)};
    for (double e : errors) worst = std::max(worst, std::abs(e));
  }
  CHECK(worst < 1e-11);
  CHECK(worst > 0);  // carried cos/sin are not the library's: not bit for bit, and not claimed to be
}

TEST_CASE("an episode lane scores what episode_cost and simulate score, bit for bit, bound and all") {
  // Weights that track (textbook gains; tuned CDNC weights), each scaled a little, and chaotic
  // ones (scaled a lot): one plant arithmetic, so the same bits even where a rounding
  // difference would grow to O(1) over a run. Not mpc: the kernels refuse it (test_mpc_kind.cpp).
  for (ControllerKind kind : kBatchKinds) {
    Config config = default_config(kind);
    const RunGrid grid = make_run_grid(config);
    Weights base;
    if (const auto& textbook = controller_info(kind).defaults) {
      base = *textbook;
    } else {
      Config offline = config;
      offline.tuning.mode = TuningMode::offline;
      base = tune(offline).weights;
    }
    std::vector<Weights> weights;
    for (int p = 0; p < 12; ++p) {
      Weights w = base;
      for (int d = 0; d < w.size(); ++d) w[d] *= p < 9 ? 1 + 0.01 * (p - 4) : 1 + 0.7 * (p - 8) * std::sin(d + 1.0);
      weights.push_back(w);
    }
    std::vector<double> bounds(weights.size());
    for (std::size_t p = 0; p < weights.size(); ++p) {
      const double cost = episode_cost(config, grid, weights[p], std::numeric_limits<double>::infinity(), nullptr);
      bounds[p] = p % 3 == 0 ? cost / 2 : std::numeric_limits<double>::infinity();  // a third cut short
    }
    Swarm::Matrix columns(base.size(), static_cast<Eigen::Index>(weights.size()));
    for (std::size_t p = 0; p < weights.size(); ++p) {
      for (int d = 0; d < base.size(); ++d) columns(d, static_cast<Eigen::Index>(p)) = weights[p][d];
    }
    for (SimdPath path : supported_paths()) {
      std::vector<double> fitness(weights.size());
      std::atomic<int> next{0};
      const detail::HorizonBatch batch{columns.data(), base.size(), bounds.data(), fitness.data(),
                                       static_cast<int>(weights.size()), &next};
      std::uint64_t advances = 0;
      detail::evaluate_episodes(path, {&config, &grid}, batch, advances);
      for (std::size_t p = 0; p < weights.size(); ++p) {
        const double expected = episode_cost(config, grid, weights[p], bounds[p], nullptr);
        CAPTURE(to_string(kind));
        CAPTURE(to_string(path));
        CAPTURE(p);
        CHECK(same_bits(fitness[p], expected));
        if (!std::isinf(bounds[p])) continue;
        const SimulationResult run = simulate(config, grid, weights[p]);
        CHECK(same_bits(fitness[p], run.outcome == Outcome::completed ? run.mse
                                                                     : std::numeric_limits<double>::infinity()));
      }
      CHECK(advances > 0);
    }
  }
}

TEST_CASE("a horizon lane scores the shaped fitness written out by hand, first weight and all") {
  // The fitness (TuningParams): Σ_j f_j Σ_i cost_weights_i · horizon_cost_weights_i · term_i(k+j)
  // plus f_H · terminal_weight · (e_x² + e_y²)(k+H), over Σ_j f_j, with f_1 = first_weight and
  // f_j = discount^(j−1) after; predicted by hand with the scalar model and controller.
  Config config;
  config.tuning.horizon = 6;
  config.tuning.first_weight = 7;
  config.tuning.discount = 0.8;
  config.tuning.terminal_weight = 300;
  config.tuning.horizon_cost_weights = {50, 40, 5, 2, 1};
  config.tuning.cost_weights = {1, 2, 1, 1, 3};
  const RunGrid grid = make_run_grid(config, config.tuning.horizon);
  const PredictionModel model(config.robot, config.sample_time, config.substeps);
  const int k = 3;
  const RobotState start{0.25, -0.05, -1.3, 0.1, -0.2};
  const TrackingError error = tracking_error(grid.reference, k, start);
  const ControllerMemory memory{{0.02, -0.01, 0.1}, {0.05, -0.02}};
  Random random(5);
  Swarm::Matrix columns(kWeightCount, 5);
  for (int p = 0; p < columns.cols(); ++p) {
    for (int d = 0; d < kWeightCount; ++d) columns(d, p) = (d >= 15 ? 0.5 : 0.4) * random.uniform();
  }
  std::vector<double> expected(static_cast<std::size_t>(columns.cols()));
  for (int p = 0; p < columns.cols(); ++p) {
    const Weights w = Swarm::weights_of(columns, p);
    RobotState state = start;
    Heading heading = Heading::of(state.theta);
    TrackingError e = error;
    ControllerMemory m = memory;
    double total = 0, norm = 0;
    for (int j = 1; j <= config.tuning.horizon; ++j) {
      const Torques tau = control(config, w, control_input(grid.reference, k + j - 1, state, e), m);
      model.advance(state, heading, tau);
      e = tracking_error(grid.reference, k + j, state);
      const auto terms = cost_terms(grid.reference, k + j, e, wheel_speeds(config.robot, state));
      const double f = j == 1 ? config.tuning.first_weight : std::pow(config.tuning.discount, j - 1);
      for (int i = 0; i < kCostTerms; ++i) {
        total += f * config.tuning.cost_weights[i] * config.tuning.horizon_cost_weights[i] * terms[i];
      }
      if (j == config.tuning.horizon) total += f * config.tuning.terminal_weight * (e.x * e.x + e.y * e.y);
      norm += f;
    }
    expected[p] = total / norm;
  }
  const detail::HorizonProblem problem{&config, &model, &grid.reference, k, start, Heading::of(start.theta),
                                       error, memory, detail::HorizonShaping::of(config.tuning)};
  for (SimdPath path : supported_paths()) {
    std::vector<double> fitness(expected.size());
    std::atomic<int> next{0};
    const detail::HorizonBatch batch{columns.data(), kWeightCount, nullptr, fitness.data(),
                                     static_cast<int>(columns.cols()), &next};
    std::uint64_t advances = 0;
    detail::evaluate_horizons(path, problem, batch, advances);
    for (std::size_t p = 0; p < expected.size(); ++p) {
      CAPTURE(to_string(path));
      CAPTURE(p);
      CHECK(std::abs(fitness[p] - expected[p]) <= 1e-9 * expected[p]);
    }
    CHECK(advances == expected.size() * static_cast<std::uint64_t>(config.tuning.horizon));
  }
  // The same weights under first_weight 1 score otherwise: the weight reaches the fitness.
  Config unweighted = config;
  unweighted.tuning.first_weight = 1;
  detail::HorizonProblem other = problem;
  other.shaping = detail::HorizonShaping::of(unweighted.tuning);
  std::vector<double> fitness(expected.size());
  std::atomic<int> next{0};
  const detail::HorizonBatch batch{columns.data(), kWeightCount, nullptr, fitness.data(),
                                   static_cast<int>(columns.cols()), &next};
  std::uint64_t advances = 0;
  detail::evaluate_horizons(SimdPath::scalar, other, batch, advances);
  for (std::size_t p = 0; p < expected.size(); ++p) CHECK(std::abs(fitness[p] - expected[p]) > 1e-6 * expected[p]);
}

TEST_CASE("tuning is byte-identical on every SIMD path, for every kind, both modes and any thread count") {
  for (ControllerKind kind : kBatchKinds) {  // mpc: no SIMD path (test_mpc_kind.cpp, threads)
   for (TuningMode mode : {TuningMode::online, TuningMode::offline}) {
    Config config = default_config(kind);
    config.trajectory.duration = 8;  // 20 samples
    config.pso.particles = 7;        // a short last group on every path with more than one lane
    config.pso.iterations = 4;
    config.tuning.horizon = 6;
    config.tuning.warmup_iterations = 12;
    config.tuning.mode = mode;
    const TuningResult reference = tune(config, {}, {.threads = 1, .simd = SimdPath::scalar});
    CHECK(reference.outcome == Outcome::completed);
    for (SimdPath path : supported_paths()) {
      for (int threads : {1, 2, 3}) {
        CAPTURE(to_string(kind));
        CAPTURE(to_string(path));
        CAPTURE(threads);
        CHECK(same_bits(reference, tune(config, {}, {.threads = threads, .simd = path})));
      }
    }
    CHECK(same_bits(reference, tune(config, {}, {.threads = 2})));  // automatic
   }
  }
}

TEST_CASE("an online run's reported best MSE is its best's horizon scored again with MODEL.md's plain fitness") {
  // The kernels add up the plain costs alongside the shaped fitness; score each sample's best
  // again, unshaped and unbounded, from the real run's state and memory at that sample.
  for (ControllerKind kind : {ControllerKind::cdnc, ControllerKind::kanayama}) {
    CAPTURE(to_string(kind));
    Config config = default_config(kind);
    config.trajectory.duration = 8;  // 20 samples
    config.tuning.warmup_iterations = 50;
    const TuningResult result = tune(config, {}, {.threads = 2});
    REQUIRE(result.outcome == Outcome::completed);
    const RunGrid grid = make_run_grid(config, config.tuning.horizon);
    const PredictionModel model(config.robot, config.sample_time, config.substeps);
    const detail::HorizonShaping plain{{1, 1, 1, 1, 1}, 0, 1, 1, static_cast<double>(config.tuning.horizon)};
    int differ = 0;
    for (std::size_t k = 0; k < result.samples.size(); ++k) {
      const Sample& row = result.samples[k];
      ControllerMemory memory;
      if (k > 0) {
        const Sample& before = result.samples[k - 1];
        memory = {{before.e_x, before.e_y, before.e_theta}, {before.tau_right, before.tau_left}};
      }
      const RobotState state{row.x, row.y, row.theta, row.v, row.omega};
      const detail::HorizonProblem problem{&config, &model, &grid.reference, static_cast<int>(k), state,
                                           Heading::of(row.theta), {row.e_x, row.e_y, row.e_theta}, memory, plain};
      const Weights& best = result.swarm[k].best_weights;
      std::vector<double> fitness(1);
      std::atomic<int> next{0};
      const detail::HorizonBatch batch{best.data(), best.size(), nullptr, fitness.data(), 1, &next};
      std::uint64_t advances = 0;
      detail::evaluate_horizons(SimdPath::scalar, problem, batch, advances);
      CAPTURE(k);
      const double reported = result.iterations[k].best_mse, scored = fitness[0];
      CHECK(std::memcmp(&reported, &scored, sizeof(double)) == 0);
      differ += result.iterations[k].best_mse != result.swarm[k].best_fitness;
    }
    CHECK(differ > 0);  // the shaped fitness is another figure
  }
}

TEST_CASE("the SIMD path's name round-trips, and automatic resolves to a supported path") {
  for (SimdPath path : {SimdPath::automatic, SimdPath::scalar, SimdPath::sse2, SimdPath::avx2, SimdPath::avx512}) {
    CHECK(parse_simd_path(to_string(path)) == path);
  }
  CHECK_FALSE(parse_simd_path("neon"));
  const SimdPath best = resolve_simd(SimdPath::automatic);
  CHECK(best != SimdPath::automatic);
  CHECK(simd_supported(best));
  CHECK(simd_lanes(SimdPath::automatic) == simd_lanes(best));
}

TEST_CASE("a path this CPU lacks is refused, not run") {
  for (SimdPath path : kSimdPaths) {
    if (simd_supported(path)) continue;
    CHECK_THROWS_AS(tune(Config{}, {}, {.simd = path}), std::invalid_argument);
  }
}
