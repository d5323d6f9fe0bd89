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

double median_tuning_seconds(const cdnc::Config& config, int runs, int threads, double& mse) {
  std::vector<double> times;
  for (int r = 0; r < runs; ++r) {
    const auto start = Clock::now();
    const cdnc::TuningResult result = cdnc::tune(config, {}, {.threads = threads});
    times.push_back(seconds_since(start));
    mse = result.mse;
  }
  return median(times);
}

//! CPU time of the calling thread [s]: on a shared machine it counts only our own work.
double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

//! Microseconds of thread CPU time per sample of a closed-loop simulate (rows recorded and
//! scored), median over `runs`.
double simulate_us_per_sample(const cdnc::Config& config, const cdnc::Weights& weights, int runs, double& mse) {
  const cdnc::RunGrid grid = cdnc::make_run_grid(config);
  constexpr int kRepeats = 50;
  std::vector<double> times;
  for (int r = 0; r < runs; ++r) {
    const double start = thread_cpu_seconds();
    for (int i = 0; i < kRepeats; ++i) mse = cdnc::simulate(config, grid, weights).mse;
    times.push_back((thread_cpu_seconds() - start) * 1e6 / (kRepeats * grid.samples));
  }
  return median(times);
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

  // Per kind: simulate per sample, then the default tuning runs (the kind's default box).
  // "evaluations/s" counts fitness evaluations: whole episodes offline, horizons online.
  for (cdnc::ControllerKind kind : kinds) {
    const cdnc::Config kind_config = cdnc::default_config(kind);
    double mse = 0;
    const double us = simulate_us_per_sample(kind_config, bench_weights(kind), runs, mse);
    std::printf("%-8s simulate: %.3f us CPU/sample (MSE %.4f with %s)\n", cdnc::to_string(kind), us, mse,
                kind == cdnc::ControllerKind::cdnc ? "fixed weights" : "textbook gains");
    cdnc::Config offline = kind_config;
    offline.tuning.mode = cdnc::TuningMode::offline;
    const double offline_s = median_tuning_seconds(offline, runs, threads, mse);
    const double offline_evaluations = offline.pso.particles * (offline.pso.iterations + 1.0);
    std::printf("%-8s default offline tuning: %.3f s (MSE %.4f, %.0f episodes/s)\n", cdnc::to_string(kind),
                offline_s, mse, offline_evaluations / offline_s);
    const double online_s = median_tuning_seconds(kind_config, runs, threads, mse);
    std::printf("%-8s default online tuning:  %.3f s (MSE %.4f, %.3g plant steps predicted, %.3g/s)\n",
                cdnc::to_string(kind), online_s, mse, cdnc::tuning_work(kind_config) / kind_config.substeps,
                cdnc::tuning_work(kind_config) / kind_config.substeps / online_s);
  }
  return sink == 12345.678 ? 1 : 0;
}
