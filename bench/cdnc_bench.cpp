// Benchmark: plant steps per second (the real plant and the prediction model) and the wall
// time of the default offline and online tuning runs, each the median of several runs.
//   cdnc_bench [--runs N] [--threads N]

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/prediction.hpp"
#include "cdnc/robot.hpp"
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

}  // namespace

int main(int argc, char** argv) {
  int runs = 5;
  int threads = 0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) {
      threads = std::max(0, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: cdnc_bench [--runs N] [--threads N]\n");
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

  double mse = 0;
  cdnc::Config offline = config;
  offline.tuning.mode = cdnc::TuningMode::offline;
  const double offline_s = median_tuning_seconds(offline, runs, threads, mse);
  std::printf("default offline tuning: %.3f s (MSE %.4f)\n", offline_s, mse);
  const double online_s = median_tuning_seconds(config, runs, threads, mse);
  std::printf("default online tuning:  %.3f s (MSE %.4f, %.3g plant steps predicted)\n", online_s, mse,
              cdnc::tuning_work(config) / config.substeps);
  return sink == 12345.678 ? 1 : 0;
}
