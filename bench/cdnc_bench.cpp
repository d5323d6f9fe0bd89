// Benchmark: plant steps per second (the real plant and the prediction model), then for each
// controller kind the time per simulated sample and the wall time of the default offline and
// online tuning runs, each the median of several runs.
//   cdnc_bench [--runs N] [--threads N] [--kind K]

#include <algorithm>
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
#include "cdnc/prediction.hpp"
#include "cdnc/robot.hpp"
#include "cdnc/simulation.hpp"
#include "cdnc/tuning.hpp"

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

//! Samples per second of one plant model, median over `runs`; `sink` keeps the work alive.
template <class Step>
double samples_per_second(int runs, Step&& step, double& sink) {
  constexpr int kSamples = 200000;
  std::vector<double> rates;
  for (int r = 0; r < runs; ++r) {
    cdnc::RobotState s = cdnc::initial_state(cdnc::Pose{});
    const auto start = Clock::now();
    for (int k = 0; k < kSamples; ++k) {
      const double phase = 0.001 * k;
      step(s, cdnc::Torques{0.5 * std::sin(phase), 0.5 * std::cos(phase)}, k % 300);
    }
    rates.push_back(kSamples / seconds_since(start));
    sink += s.x;
  }
  return median(rates);
}

//! Wall time and process CPU time of one tuning run, medians over `runs`. With one thread the
//! CPU time is the work itself, whatever else the machine runs.
struct TuningTime {
  double wall = 0, cpu = 0;
};

TuningTime median_tuning_seconds(const cdnc::Config& config, int runs, int threads, double& mse) {
  std::vector<double> walls, cpus;
  for (int r = 0; r < runs; ++r) {
    const auto start = Clock::now();
    const std::clock_t cpu_start = std::clock();
    const cdnc::TuningResult result = cdnc::tune(config, {}, {.threads = threads});
    cpus.push_back(static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
    walls.push_back(seconds_since(start));
    mse = result.mse;
  }
  return {median(walls), median(cpus)};
}

//! CPU time of the calling thread [s]: on a shared machine it counts only our own work.
double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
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

}  // namespace

int main(int argc, char** argv) {
  int runs = 5;
  int threads = 0;
  std::vector<cdnc::ControllerKind> kinds(cdnc::kControllerKinds.begin(), cdnc::kControllerKinds.end());
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) {
      threads = std::max(0, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--kind") && i + 1 < argc) {
      const std::string name = argv[++i];
      kinds.clear();
      for (cdnc::ControllerKind kind : cdnc::kControllerKinds) {
        if (name == cdnc::to_string(kind)) kinds.push_back(kind);
      }
      if (kinds.empty()) {
        std::fprintf(stderr, "cdnc_bench: --kind must be cdnc, kanayama or ramsete\n");
        return 2;
      }
    } else {
      std::fprintf(stderr, "usage: cdnc_bench [--runs N] [--threads N] [--kind cdnc|kanayama|ramsete]\n");
      return 2;
    }
  }

  const cdnc::Config config;
  const auto table = cdnc::disturbance_table(config.disturbance, config.sample_time, config.substeps, 300);
  double sink = 0;
  const double plant = samples_per_second(runs, [&](cdnc::RobotState& s, cdnc::Torques tau, int k) {
    cdnc::advance_sample(config.robot, s, tau, config.sample_time, config.substeps, table, k);
  }, sink);
  const cdnc::PredictionModel prediction(config.robot, config.sample_time, config.substeps);
  cdnc::Heading heading = cdnc::Heading::of(0.0);
  const double model = samples_per_second(runs, [&](cdnc::RobotState& s, cdnc::Torques tau, int) {
    prediction.advance(s, heading, tau);
  }, sink);

  std::printf("machine: %u hardware threads; tuning threads: %s; median of %d runs\n",
              std::thread::hardware_concurrency(), threads ? std::to_string(threads).c_str() : "default",
              runs);
  std::printf("real plant (RK4, %d substeps, disturbance): %.3g plant steps/s (%.3g substeps/s)\n",
              config.substeps, plant, plant * config.substeps);
  std::printf("prediction model (no disturbance):          %.3g plant steps/s (%.3g substeps/s)\n",
              model, model * config.substeps);

  // Simulate per sample, every kind interleaved; then each kind's default tuning runs (its
  // default box). "episodes/s" counts offline fitness evaluations (whole runs).
  std::vector<cdnc::Config> configs;
  std::vector<cdnc::Weights> weights;
  for (cdnc::ControllerKind kind : kinds) {
    configs.push_back(cdnc::default_config(kind));
    weights.push_back(bench_weights(kind));
  }
  std::vector<double> mses;
  const std::vector<double> us = simulate_us_per_sample(configs, weights, runs, mses);
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    std::printf("%-8s simulate: %.3f us CPU/sample (MSE %.4f with %s)\n", cdnc::to_string(kinds[i]), us[i],
                mses[i], kinds[i] == cdnc::ControllerKind::cdnc ? "fixed weights" : "textbook gains");
  }
  for (const cdnc::Config& kind_config : configs) {
    const char* name = cdnc::to_string(kind_config.controller.kind);
    double mse = 0;
    cdnc::Config offline = kind_config;
    offline.tuning.mode = cdnc::TuningMode::offline;
    const TuningTime offline_s = median_tuning_seconds(offline, runs, threads, mse);
    const double offline_evaluations = offline.pso.particles * (offline.pso.iterations + 1.0);
    std::printf("%-8s default offline tuning: %.3f s wall, %.3f s CPU (MSE %.4f, %.0f episodes/s wall)\n", name,
                offline_s.wall, offline_s.cpu, mse, offline_evaluations / offline_s.wall);
    const TuningTime online_s = median_tuning_seconds(kind_config, runs, threads, mse);
    const double predicted = cdnc::tuning_work(kind_config) / kind_config.substeps;
    std::printf("%-8s default online tuning:  %.3f s wall, %.3f s CPU (MSE %.4f, at most %.3g plant steps "
                "predicted, %.3g/s wall)\n",
                name, online_s.wall, online_s.cpu, mse, predicted, predicted / online_s.wall);
  }
  return sink == 12345.678 ? 1 : 0;
}
