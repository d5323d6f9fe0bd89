// Benchmark: each optimiser's overhead, the share of a default tuning run's wall time spent
// outside the batch kernels' calls (TuningResult::kernel_seconds), for the CDNC off line and
// on line and Kanayama off line. Median over --runs runs, one thread (the kernels' share does
// not depend on it). Online PSO moves its particles inside the kernels' claims, so its overhead
// is not separable: it is printed as "–" (its time is the yardstick instead).
// For the pagmo optimisers the time outside the kernels is split into pagmo's own generations
// (sampling and update: the algorithm's inherent cost), the recording passes (the price of
// batching an algorithm that takes no bfe, pagmo_search.hpp) and the rest (re-scoring set-up,
// records, the plant, the tuned run); "floor" is the share that pagmo's generations alone would
// leave with nothing else outside the kernels, generations / (generations + kernels). Every
// column is the median over the runs of that run's figure.
//   cdnc_optimizer_bench [--runs N] [--optimizers pso,cmaes,xnes,sade]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/tuning/tuning.hpp"

namespace {

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace cdnc;
  int runs = 5;
  std::vector<OptimizerKind> optimizers = {OptimizerKind::pso, OptimizerKind::cmaes, OptimizerKind::xnes,
                                           OptimizerKind::sade};
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--optimizers") == 0 && i + 1 < argc) {
      optimizers.clear();
      const std::string list = argv[++i];
      for (OptimizerKind k : {OptimizerKind::pso, OptimizerKind::cmaes, OptimizerKind::xnes, OptimizerKind::sade}) {
        if (list.find(to_string(k)) != std::string::npos) optimizers.push_back(k);
      }
    } else {
      std::fprintf(stderr, "usage: cdnc_optimizer_bench [--runs N] [--optimizers pso,cmaes,xnes,sade]\n");
      return 2;
    }
  }
  struct Setting {
    const char* name;
    ControllerKind kind;
    TuningMode mode;
  };
  const Setting settings[] = {{"cdnc online", ControllerKind::cdnc, TuningMode::online},
                              {"cdnc offline", ControllerKind::cdnc, TuningMode::offline},
                              {"kanayama offline", ControllerKind::kanayama, TuningMode::offline}};
  std::printf("%-17s %-6s %9s %9s %9s %9s %9s %9s %7s %12s\n", "setting", "optim.", "wall [s]", "kernels",
              "pagmo", "recording", "rest", "overhead", "floor", "evaluations");
  TuningOptions options;
  options.threads = 1;
  for (const Setting& setting : settings) {
    for (OptimizerKind optimizer : optimizers) {
      Config config = default_config(setting.kind);
      config.tuning.mode = setting.mode;
      config.tuning.optimizer = optimizer;
      std::vector<double> wall, kernels, shares, generations, recordings, rests, floors;
      std::uint64_t evaluations = 0;
      for (int r = 0; r < runs; ++r) {
        const auto start = std::chrono::steady_clock::now();
        const TuningResult result = tune(config, {}, options);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        wall.push_back(seconds);
        kernels.push_back(result.kernel_seconds);
        shares.push_back(1 - result.kernel_seconds / seconds);
        generations.push_back(result.generation_seconds);
        recordings.push_back(result.recording_seconds);
        rests.push_back(seconds - result.kernel_seconds - result.generation_seconds - result.recording_seconds);
        const double inherent = result.generation_seconds + result.kernel_seconds;
        floors.push_back(inherent > 0 ? result.generation_seconds / inherent : 0.0);
        evaluations = result.evaluations;
      }
      const bool separable = !(optimizer == OptimizerKind::pso && setting.mode == TuningMode::online);
      char overhead[32] = "–", floor[32] = "–", pagmo[32] = "–", recording[32] = "–", rest[32] = "–";
      if (separable) std::snprintf(overhead, sizeof overhead, "%.1f %%", 100 * median(shares));
      if (optimizer != OptimizerKind::pso) {
        std::snprintf(floor, sizeof floor, "%.0f %%", 100 * median(floors));
        std::snprintf(pagmo, sizeof pagmo, "%.3f", median(generations));
        std::snprintf(recording, sizeof recording, "%.3f", median(recordings));
        std::snprintf(rest, sizeof rest, "%.3f", median(rests));
      }
      std::printf("%-17s %-6s %9.3f %9.3f %9s %9s %9s %9s %7s %12llu\n", setting.name, to_string(optimizer),
                  median(wall), median(kernels), pagmo, recording, rest, overhead, floor,
                  static_cast<unsigned long long>(evaluations));
    }
  }
  return 0;
}
