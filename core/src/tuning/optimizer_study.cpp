#include "cdnc/tuning/optimizer_study.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdnc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

//! The value at fraction q of sorted values, interpolated linearly (numpy's default).
double at_fraction(const std::vector<double>& sorted, double q) {
  const double position = q * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  const double a = sorted[below], b = sorted[above];
  if (a == b || position == static_cast<double>(below)) return a;
  if (std::isinf(a) || std::isinf(b)) return std::isinf(a) ? a : b;
  return a + (position - static_cast<double>(below)) * (b - a);
}

}  // namespace

Config optimizer_config(const Config& base, OptimizerKind optimizer, std::uint64_t seed) {
  Config config = base;
  config.tuning.optimizer = optimizer;
  config.pso.seed = seed;
  return config;
}

OptimizerRun optimizer_run(const TuningResult& result, std::uint64_t seed) {
  OptimizerRun run;
  run.optimizer = result.optimizer;
  run.seed = seed;
  run.outcome = result.outcome;
  run.mse = result.outcome == Outcome::completed ? result.mse : kInf;
  run.rms_position = result.metrics.rms_position;
  run.evaluations = result.evaluations;
  if (result.mode == TuningMode::offline) {
    for (const IterationRecord& record : result.iterations) {
      run.curve_evaluations.push_back(record.evaluations);
      run.curve_value.push_back(record.best_mse);
    }
  } else {
    // The real run's MSE so far: mean of c(k) over the samples taken, against the
    // evaluations spent to choose their torques.
    double total = 0;
    const std::size_t n = std::min(result.samples.size(), result.iterations.size());
    for (std::size_t k = 0; k < n; ++k) {
      total += result.samples[k].cost;
      run.curve_evaluations.push_back(result.iterations[k].evaluations);
      run.curve_value.push_back(total / static_cast<double>(k + 1));
    }
  }
  return run;
}

Quartiles quartiles(std::vector<double> values) {
  if (values.empty()) return {kNaN, kNaN, kNaN};
  for (double& v : values) v = v != v ? kInf : v;
  std::sort(values.begin(), values.end());
  return {at_fraction(values, 0.25), at_fraction(values, 0.5), at_fraction(values, 0.75)};
}

OptimizerStudySummary summarise_optimizer_runs(const std::vector<OptimizerRun>& runs) {
  OptimizerStudySummary summary;
  double first = kInf, last = 0;
  for (const OptimizerRun& run : runs) {
    if (run.curve_evaluations.empty()) continue;
    first = std::min(first, static_cast<double>(run.curve_evaluations.front()));
    last = std::max(last, static_cast<double>(run.curve_evaluations.back()));
  }
  if (first <= last) {
    for (int i = 0; i < kCurvePoints; ++i) {
      summary.grid.push_back(first + (last - first) * i / (kCurvePoints - 1));
    }
  }
  std::vector<OptimizerKind> order;
  for (const OptimizerRun& run : runs) {
    if (std::find(order.begin(), order.end(), run.optimizer) == order.end()) order.push_back(run.optimizer);
  }
  for (OptimizerKind kind : order) {
    OptimizerSummary s;
    s.optimizer = kind;
    std::vector<double> mse, rms, evaluations, rates;
    std::vector<std::vector<double>> at_grid(summary.grid.size());
    for (const OptimizerRun& run : runs) {
      if (run.optimizer != kind) continue;
      ++s.runs;
      if (run.outcome != Outcome::completed) ++s.diverged;
      mse.push_back(run.mse);
      rms.push_back(run.rms_position.value_or(kInf));
      evaluations.push_back(static_cast<double>(run.evaluations));
      rates.push_back(run.seconds > 0 ? static_cast<double>(run.evaluations) / run.seconds : kNaN);
      std::size_t r = 0;
      double value = kInf;
      for (std::size_t g = 0; g < summary.grid.size(); ++g) {
        while (r < run.curve_evaluations.size() && static_cast<double>(run.curve_evaluations[r]) <= summary.grid[g]) {
          value = run.curve_value[r++];
        }
        at_grid[g].push_back(value);
      }
    }
    s.mse = quartiles(mse);
    s.rms_position = quartiles(rms);
    s.evaluations = quartiles(evaluations);
    rates.erase(std::remove_if(rates.begin(), rates.end(), [](double v) { return v != v; }), rates.end());
    s.evaluations_per_second = quartiles(rates);
    s.final_mse = mse;
    for (double& v : s.final_mse) v = v != v ? kInf : v;
    std::sort(s.final_mse.begin(), s.final_mse.end());
    for (auto& values : at_grid) s.curve.push_back(quartiles(std::move(values)));
    summary.optimizers.push_back(std::move(s));
  }
  return summary;
}

}  // namespace cdnc
