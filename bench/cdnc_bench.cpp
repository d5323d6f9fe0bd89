// Benchmark: nanoseconds per RK4 substep of the real plant, of the prediction model (one robot)
// and of the batch kernel on every SIMD path this CPU has (per robot: a call advances a lane
// each); then for each controller kind the time per simulated sample and the wall and CPU time
// of the default offline and online tuning runs; and MuJoCo's step (engine mujoco, PLANT.md) with
// each integrator. Every figure is the median of several runs.
//   cdnc_bench [--runs N] [--threads N] [--kind K] [--simd PATH] [--json] [--mujoco]
// --mujoco: only the MuJoCo figures.

#include <algorithm>
#include <array>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <ctime>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/plant/prediction.hpp"
#include "cdnc/plant/robot.hpp"
#include "cdnc/plant/simulation.hpp"
#include "cdnc/kernels/simd.hpp"
#include "cdnc/controllers/mpc.hpp"
#include "cdnc/tuning/tuning.hpp"
#include "kernels/horizon_batch.hpp"  // white-box: the batch kernel alone
#include "plant/mujoco_engine.hpp"     // engine mujoco's integrator alone

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : (values[n / 2 - 1] + values[n / 2]) / 2;
}

//! CPU time of the calling thread [s]: on a shared machine it counts only our own work.
double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

//! Nanoseconds per substep of one plant model (thread CPU time), median over `runs`; `step`
//! advances `robots` robots by one sample; `sink` keeps the work alive.
template <class Step>
double ns_per_substep(int runs, int substeps, int robots, Step&& step, double& sink) {
  constexpr int kSamples = 200000;
  std::vector<double> times;
  for (int r = 0; r < runs; ++r) {
    const double start = thread_cpu_seconds();
    for (int k = 0; k < kSamples / robots; ++k) {
      const double phase = 0.001 * k;
      sink += step(cdnc::Torques{0.5 * std::sin(phase), 0.5 * std::cos(phase)}, k % 300);
    }
    times.push_back((thread_cpu_seconds() - start) * 1e9 / (kSamples / robots * robots * substeps));
  }
  return median(times);
}

//! MuJoCo's step at the default 1 ms (engine mujoco's real robot): microseconds of thread CPU
//! time and of wall time per step over 120 s of stepping (one model load included), medians over
//! `runs`. The torques wander as a controller's would, within traction at μ = 1.
struct MujocoTime {
  double cpu_us = 0, wall_us = 0;
  double run_wall = 0;  ///< [s] for the 120 s
};

MujocoTime mujoco_step_time(cdnc::MujocoIntegrator integrator, int runs, double& sink) {
  constexpr double kDuration = 120.0;
  cdnc::MujocoParams settings;
  settings.integrator = integrator;
  const long steps = std::lround(kDuration / settings.timestep);
  std::vector<double> cpus, walls;
  for (int r = 0; r < runs; ++r) {
    const auto start = Clock::now();
    const double cpu_start = thread_cpu_seconds();
    cdnc::MujocoEngine engine(cdnc::RobotParams{}, settings, cdnc::Pose{});
    for (long i = 0; i < steps; ++i) {
      const double phase = 0.0005 * static_cast<double>(i);
      engine.step({0.3 * std::sin(phase) + 0.05, 0.3 * std::cos(1.3 * phase)});
    }
    sink += engine.state().x;
    cpus.push_back(thread_cpu_seconds() - cpu_start);
    walls.push_back(seconds_since(start));
  }
  const double n = static_cast<double>(steps);
  return {median(cpus) * 1e6 / n, median(walls) * 1e6 / n, median(walls)};
}

//! Wall time and process CPU time of one tuning run, medians over `runs`. With one thread the
//! CPU time is the work itself, whatever else the machine runs.
struct TuningTime {
  double wall = 0, cpu = 0;
  double mse = 0;
  std::uint64_t substeps = 0;  ///< RK4 substeps integrated (plant and prediction)
};

TuningTime median_tuning_seconds(const cdnc::Config& config, int runs, const cdnc::TuningOptions& options) {
  std::vector<double> walls, cpus;
  TuningTime time;
  for (int r = 0; r < runs; ++r) {
    const auto start = Clock::now();
    const std::clock_t cpu_start = std::clock();
    const cdnc::TuningResult result = cdnc::tune(config, {}, options);
    cpus.push_back(static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
    walls.push_back(seconds_since(start));
    time.mse = result.mse;
    time.substeps = result.substeps;
  }
  time.wall = median(walls);
  time.cpu = median(cpus);
  return time;
}

//! A run's 1 -> 2 thread scaling: one- and two-thread runs alternated (so a change in the
//! machine's load hits both alike), medians of each.
struct Scaling {
  TuningTime one, two;
};

Scaling thread_scaling(const cdnc::Config& config, int runs, cdnc::TuningOptions options) {
  std::vector<double> walls[2], cpus[2];
  Scaling scaling;
  for (int r = 0; r < runs; ++r) {
    for (int t = 0; t < 2; ++t) {
      options.threads = t + 1;
      const TuningTime time = median_tuning_seconds(config, 1, options);
      walls[t].push_back(time.wall);
      cpus[t].push_back(time.cpu);
    }
  }
  scaling.one = {median(walls[0]), median(cpus[0])};
  scaling.two = {median(walls[1]), median(cpus[1])};
  return scaling;
}

//! Microseconds of thread CPU time per sample of a closed-loop simulate (rows recorded and
//! scored), for each kind, median over 8 × `runs` trials with the kinds interleaved, so that a
//! change in the machine's load hits every kind alike.
std::vector<double> simulate_us_per_sample(const std::vector<cdnc::Config>& configs,
                                           const std::vector<cdnc::Weights>& weights, int runs,
                                           std::vector<double>& mse) {
  constexpr int kRepeats = 20;
  std::vector<cdnc::RunGrid> grids;
  for (const cdnc::Config& config : configs) grids.push_back(cdnc::make_run_grid(config));
  std::vector<std::vector<double>> times(configs.size());
  mse.assign(configs.size(), 0.0);
  for (int trial = 0; trial < 8 * runs; ++trial) {
    for (std::size_t i = 0; i < configs.size(); ++i) {
      const double start = thread_cpu_seconds();
      for (int r = 0; r < kRepeats; ++r) mse[i] = cdnc::simulate(configs[i], grids[i], weights[i]).mse;
      times[i].push_back((thread_cpu_seconds() - start) * 1e6 / (kRepeats * grids[i].samples));
    }
  }
  std::vector<double> medians;
  for (auto& t : times) medians.push_back(median(t));
  return medians;
}

//! Weights for a kind's simulate: the textbook gains, or the CDNC weights of the unit tests.
cdnc::Weights bench_weights(cdnc::ControllerKind kind) {
  if (const auto& defaults = cdnc::controller_info(kind).defaults) return *defaults;
  return {0.5, 0.1, 0.2, 0.3, 0.1, 0.2, 1.0, 0.2, 0.3, 1.5, 0.5, 1.0, 1.5, -0.5, -1.0, 0.3, 0.3};
}

//! MPC's solver on a closed-loop run (controller.kind mpc, default weights): the wall time of
//! every solve and its iterations, over `runs` runs of `config`.
struct MpcTime {
  double median_solve = 0, p90_solve = 0, max_solve = 0;  ///< [s]
  double iterations_per_solve = 0;
  double run_wall = 0;  ///< median wall time of a whole run [s]
  double mse = 0, rms_position = 0;
};

MpcTime mpc_solve_times(const cdnc::Config& config, int runs) {
  std::vector<double> solves, walls;
  double iterations = 0;
  MpcTime time;
  const cdnc::MpcParams params =
      cdnc::mpc_params(*cdnc::controller_info(cdnc::ControllerKind::mpc).defaults, config.controller.mpc);
  for (int r = 0; r < runs; ++r) {
    const auto start = Clock::now();
    const cdnc::MpcRunResult result = cdnc::simulate_mpc(config, params);
    walls.push_back(seconds_since(start));
    solves.insert(solves.end(), result.solve_seconds.begin(), result.solve_seconds.end());
    for (const cdnc::MpcPlan& plan : result.plans) iterations += plan.iterations;
    time.mse = result.run.mse;
    time.rms_position = result.run.metrics.rms_position.value_or(NAN);
  }
  std::sort(solves.begin(), solves.end());
  time.median_solve = median(solves);
  time.p90_solve = solves[solves.size() * 9 / 10];
  time.max_solve = solves.back();
  time.iterations_per_solve = iterations / static_cast<double>(solves.size());
  time.run_wall = median(walls);
  return time;
}

//! The figures, printed as text or as one JSON object.
struct Report {
  bool json = false;
  std::vector<std::pair<std::string, std::string>> fields;  ///< JSON key, JSON value

  void number(const std::string& key, double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", value);
    fields.emplace_back(key, text);
  }
  void string(const std::string& key, const std::string& value) { fields.emplace_back(key, '"' + value + '"'); }
  template <class... Args>
  void line(const char* format, Args... args) {
    if (!json) std::printf(format, args...);
  }
  void print_json() const {
    std::printf("{");
    for (std::size_t i = 0; i < fields.size(); ++i) {
      std::printf("%s\"%s\": %s", i ? ", " : "", fields[i].first.c_str(), fields[i].second.c_str());
    }
    std::printf("}\n");
  }
};

int usage() {
  std::fprintf(stderr, "usage: cdnc_bench [--runs N] [--threads N] [--kind cdnc|kanayama|ramsete|mpc] "
                       "[--simd auto|scalar|sse2|avx2|avx512] [--json] [--mujoco]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 5;
  cdnc::TuningOptions options;
  Report report;
  std::vector<cdnc::ControllerKind> kinds(cdnc::kControllerKinds.begin(), cdnc::kControllerKinds.end());
  bool only_mujoco = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) {
      options.threads = std::max(0, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--json")) {
      report.json = true;
    } else if (!std::strcmp(argv[i], "--mujoco")) {
      only_mujoco = true;
    } else if (!std::strcmp(argv[i], "--simd") && i + 1 < argc) {
      const auto path = cdnc::parse_simd_path(argv[++i]);
      if (!path || !cdnc::simd_supported(*path)) {
        std::fprintf(stderr, "cdnc_bench: --simd %s is not a path this CPU supports\n", argv[i]);
        return 2;
      }
      options.simd = *path;
    } else if (!std::strcmp(argv[i], "--kind") && i + 1 < argc) {
      const std::string name = argv[++i];
      kinds.clear();
      for (cdnc::ControllerKind kind : cdnc::kControllerKinds) {
        if (name == cdnc::to_string(kind)) kinds.push_back(kind);
      }
      if (kinds.empty()) return usage();
    } else {
      return usage();
    }
  }

  const cdnc::SimdPath path = cdnc::resolve_simd(options.simd);
  report.line("machine: %u hardware threads; tuning threads: %s; SIMD path: %s (%d lanes); median of %d runs\n",
              std::thread::hardware_concurrency(),
              options.threads ? std::to_string(options.threads).c_str() : "default",
              std::string(cdnc::to_string(path)).c_str(), cdnc::simd_lanes(path), runs);
  report.number("hardware_threads", std::thread::hardware_concurrency());
  report.number("threads", options.threads);
  report.string("simd_path", std::string(cdnc::to_string(path)));
  report.number("simd_lanes", cdnc::simd_lanes(path));
  report.number("runs", runs);

  // Engine mujoco: MuJoCo's own step, each integrator, 120 s at 1 ms.
  double mujoco_sink = 0;
  for (const cdnc::MujocoIntegrator integrator : {cdnc::MujocoIntegrator::euler, cdnc::MujocoIntegrator::rk4}) {
    const std::string name = integrator == cdnc::MujocoIntegrator::rk4 ? "rk4" : "euler";
    const MujocoTime t = mujoco_step_time(integrator, runs, mujoco_sink);
    report.line("mujoco %-5s 1 ms step:            %6.2f us CPU/step, %6.2f us wall (120 s: %.2f s wall)\n",
                name.c_str(), t.cpu_us, t.wall_us, t.run_wall);
    report.number("mujoco_" + name + "_us_per_step", t.cpu_us);
    report.number("mujoco_" + name + "_wall_us_per_step", t.wall_us);
    report.number("mujoco_" + name + "_120s_wall_s", t.run_wall);
  }
  if (!std::isfinite(mujoco_sink)) report.line("(the MuJoCo robot left the floor)\n");

  // The engines end to end (PLANT.md's targets): a 120 s Kanayama simulate and the default
  // on-line CDNC run, each on engine model and engine mujoco (1 ms Euler), medians of thread
  // CPU time (one tuning thread, so CPU time is the work whatever else the machine runs).
  {
    cdnc::Config kanayama = cdnc::default_config(cdnc::ControllerKind::kanayama);
    const cdnc::Weights gains = *cdnc::controller_info(cdnc::ControllerKind::kanayama).defaults;
    cdnc::TuningOptions one;
    one.threads = 1;
    cdnc::Config online;  // the default run
    double engine_sink = 0;
    std::array<double, 2> simulate_cpu{}, simulate_wall{}, online_cpu{};
    for (int e = 0; e < 2; ++e) {
      const auto engine = e == 0 ? cdnc::PlantEngine::model : cdnc::PlantEngine::mujoco;
      kanayama.plant.engine = engine;
      online.plant.engine = engine;
      std::vector<double> cpus, walls;
      for (int r = 0; r < runs; ++r) {
        const auto start = Clock::now();
        const double cpu_start = thread_cpu_seconds();
        engine_sink += cdnc::simulate(kanayama, gains).mse;
        cpus.push_back(thread_cpu_seconds() - cpu_start);
        walls.push_back(seconds_since(start));
      }
      simulate_cpu[e] = median(cpus);
      simulate_wall[e] = median(walls);
      online_cpu[e] = median_tuning_seconds(online, runs, one).cpu;
    }
    report.line("simulate kanayama 120 s, model:    %8.4f s CPU\n", simulate_cpu[0]);
    report.line("simulate kanayama 120 s, mujoco:   %8.4f s CPU, %.3f s wall (%.0fx the model)\n",
                simulate_cpu[1], simulate_wall[1], simulate_cpu[1] / simulate_cpu[0]);
    report.line("default online cdnc, model:        %8.3f s CPU\n", online_cpu[0]);
    report.line("default online cdnc, mujoco:       %8.3f s CPU (%.2fx the model)\n", online_cpu[1],
                online_cpu[1] / online_cpu[0]);
    report.number("engine_model_kanayama_simulate_cpu_s", simulate_cpu[0]);
    report.number("engine_mujoco_kanayama_simulate_cpu_s", simulate_cpu[1]);
    report.number("engine_mujoco_kanayama_simulate_wall_s", simulate_wall[1]);
    report.number("engine_model_online_cdnc_cpu_s", online_cpu[0]);
    report.number("engine_mujoco_online_cdnc_cpu_s", online_cpu[1]);
    if (!std::isfinite(engine_sink)) report.line("(a run diverged)\n");
  }
  if (only_mujoco) {
    if (report.json) report.print_json();
    return 0;
  }

  // Plant models, ns of thread CPU time per RK4 substep (per robot).
  const cdnc::Config config;
  const int substeps = config.substeps;
  const auto table = cdnc::disturbance_table(config.disturbance, config.sample_time, substeps, 300);
  double sink = 0;
  cdnc::RobotState plant_state = cdnc::initial_state(cdnc::Pose{});
  cdnc::Heading plant_heading = cdnc::Heading::of(0.0);
  const double plant = ns_per_substep(runs, substeps, 1, [&](cdnc::Torques tau, int k) {
    cdnc::advance_sample(config.robot, plant_state, plant_heading, tau, config.sample_time, substeps, table, k);
    return plant_state.x;
  }, sink);
  const cdnc::PredictionModel model(config.robot, config.sample_time, substeps);
  cdnc::RobotState model_state = cdnc::initial_state(cdnc::Pose{});
  cdnc::Heading heading = cdnc::Heading::of(0.0);
  const double prediction = ns_per_substep(runs, substeps, 1, [&](cdnc::Torques tau, int) {
    model.advance(model_state, heading, tau);
    return model_state.x;
  }, sink);
  report.line("real plant (RK4, disturbance):     %6.2f ns/substep\n", plant);
  report.line("prediction model (one robot):      %6.2f ns/substep\n", prediction);
  report.number("plant_ns_per_substep", plant);
  report.number("prediction_ns_per_substep", prediction);
  for (cdnc::SimdPath batch : cdnc::kSimdPaths) {
    if (!cdnc::simd_supported(batch)) continue;
    const int lanes = cdnc::simd_lanes(batch);
    // 7 fields (x y θ v ω cos sin) of `lanes` robots, each lane with its own torques.
    std::vector<double> state(7 * static_cast<std::size_t>(lanes), 0.0), torques(2 * static_cast<std::size_t>(lanes));
    for (int l = 0; l < lanes; ++l) state[5 * lanes + l] = 1.0;  // cos θ
    const double ns = ns_per_substep(runs, substeps, lanes, [&](cdnc::Torques tau, int) {
      for (int l = 0; l < lanes; ++l) {
        torques[l] = tau.right * (1 + 0.01 * l);
        torques[lanes + l] = tau.left;
      }
      cdnc::detail::advance_batch(batch, model, state.data(), torques.data());
      return state[0];
    }, sink);
    const std::string name(cdnc::to_string(batch));
    report.line("batch %-7s (%d lanes):           %6.2f ns/substep per robot\n", name.c_str(), lanes, ns);
    report.number("batch_" + name + "_ns_per_substep", ns);
  }

  // Simulate per sample, every kind interleaved; then each kind's default tuning runs (its
  // default box). "episodes/s" counts offline fitness evaluations (whole runs).
  std::vector<cdnc::Config> configs;
  std::vector<cdnc::Weights> weights;
  // mpc solves at every sample (its own figures below): a default offline tuning would take
  // minutes, so it is not among these.
  const bool with_mpc = std::find(kinds.begin(), kinds.end(), cdnc::ControllerKind::mpc) != kinds.end();
  kinds.erase(std::remove(kinds.begin(), kinds.end(), cdnc::ControllerKind::mpc), kinds.end());
  for (cdnc::ControllerKind kind : kinds) {
    configs.push_back(cdnc::default_config(kind));
    weights.push_back(bench_weights(kind));
  }
  std::vector<double> mses;
  const std::vector<double> us = simulate_us_per_sample(configs, weights, runs, mses);
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    const std::string name = cdnc::to_string(kinds[i]);
    report.line("%-8s simulate: %.3f us CPU/sample (MSE %.4f with %s)\n", name.c_str(), us[i], mses[i],
                kinds[i] == cdnc::ControllerKind::cdnc ? "fixed weights" : "textbook gains");
    report.number(name + "_simulate_us_per_sample", us[i]);
  }
  for (const cdnc::Config& kind_config : configs) {
    const std::string name = cdnc::to_string(kind_config.controller.kind);
    cdnc::Config offline = kind_config;
    offline.tuning.mode = cdnc::TuningMode::offline;
    const TuningTime off = median_tuning_seconds(offline, runs, options);
    const double episodes = offline.pso.particles * (offline.pso.iterations + 1.0);
    report.line("%-8s default offline tuning: %.4f s wall, %.4f s CPU (MSE %.4f, %.0f episodes/s wall)\n",
                name.c_str(), off.wall, off.cpu, off.mse, episodes / off.wall);
    const TuningTime on = median_tuning_seconds(kind_config, runs, options);
    // CPU ns per substep integrated, the prediction's and the real plant's together.
    const double ns = on.cpu * 1e9 / static_cast<double>(on.substeps);
    report.line("%-8s default online tuning:  %.4f s wall, %.4f s CPU (MSE %.4f, %.3g substeps, "
                "%.2f ns CPU each)\n",
                name.c_str(), on.wall, on.cpu, on.mse, static_cast<double>(on.substeps), ns);
    report.number(name + "_offline_wall_s", off.wall);
    report.number(name + "_offline_cpu_s", off.cpu);
    report.number(name + "_offline_mse", off.mse);
    report.number(name + "_online_wall_s", on.wall);
    report.number(name + "_online_cpu_s", on.cpu);
    report.number(name + "_online_mse", on.mse);
    report.number(name + "_online_substeps", static_cast<double>(on.substeps));
    report.number(name + "_online_ns_per_substep", ns);
  }
  // 1 -> 2 threads for each kind's default runs: whether the second thread pays (a wall
  // speed-up) and what it costs (the CPU ratio; 1 is free).
  for (const cdnc::Config& kind_config : configs) {
    const std::string name = cdnc::to_string(kind_config.controller.kind);
    for (cdnc::TuningMode mode : {cdnc::TuningMode::offline, cdnc::TuningMode::online}) {
      cdnc::Config mode_config = kind_config;
      mode_config.tuning.mode = mode;
      const Scaling s = thread_scaling(mode_config, runs, options);
      const std::string key = name + "_" + cdnc::to_string(mode) + "_scaling";
      report.line("%-8s %-7s 1 -> 2 threads: wall %.4f -> %.4f s (%.2fx faster), CPU %.4f -> %.4f s "
                  "(%.2fx the CPU)\n",
                  name.c_str(), cdnc::to_string(mode), s.one.wall, s.two.wall, s.one.wall / s.two.wall,
                  s.one.cpu, s.two.cpu, s.two.cpu / s.one.cpu);
      report.number(key + "_wall_1_s", s.one.wall);
      report.number(key + "_wall_2_s", s.two.wall);
      report.number(key + "_cpu_1_s", s.one.cpu);
      report.number(key + "_cpu_2_s", s.two.cpu);
      report.number(key + "_speedup", s.one.wall / s.two.wall);
      report.number(key + "_cpu_ratio", s.two.cpu / s.one.cpu);
    }
  }
  if (with_mpc) {
    // The default run (300 samples, H = 20), then a 10 000-sample one: the time per sample must
    // not grow beyond the solve's.
    const cdnc::Config mpc_config = cdnc::default_config(cdnc::ControllerKind::mpc);
    const MpcTime t = mpc_solve_times(mpc_config, runs);
    report.line("mpc      default run: %.0f solves/s (median solve %.3f ms, p90 %.3f ms, max %.3f ms), "
                "%.2f iterations/solve, %.3f s wall a run (MSE %.4f, RMS position after settle %.2f cm)\n",
                1 / t.median_solve, t.median_solve * 1e3, t.p90_solve * 1e3, t.max_solve * 1e3,
                t.iterations_per_solve, t.run_wall, t.mse, t.rms_position * 100);
    cdnc::Config long_run = mpc_config;
    long_run.trajectory.duration = 10000 * mpc_config.sample_time;
    const MpcTime l = mpc_solve_times(long_run, 1);
    report.line("mpc      10000-sample run: %.0f solves/s (median solve %.3f ms), %.2f iterations/solve, "
                "%.3f s wall (%.3f ms a sample)\n",
                1 / l.median_solve, l.median_solve * 1e3, l.iterations_per_solve, l.run_wall,
                l.run_wall * 1e3 / 10000);
    report.number("mpc_solves_per_second", 1 / t.median_solve);
    report.number("mpc_median_solve_ms", t.median_solve * 1e3);
    report.number("mpc_p90_solve_ms", t.p90_solve * 1e3);
    report.number("mpc_iterations_per_solve", t.iterations_per_solve);
    report.number("mpc_run_wall_s", t.run_wall);
    report.number("mpc_mse", t.mse);
    report.number("mpc_rms_position", t.rms_position);
    report.number("mpc_long_ms_per_sample", l.run_wall * 1e3 / 10000);
    report.number("mpc_long_iterations_per_solve", l.iterations_per_solve);
  }
  if (report.json) report.print_json();
  return sink == 12345.678 ? 1 : 0;
}
