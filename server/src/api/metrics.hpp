#pragma once
// GET /metrics: the Prometheus text format 0.0.4. Request counts and durations are recorded by
// the server's logger (one call per finished request); the gauges are read when scraped.

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <tuple>

#include "jobs/run_manager.hpp"

namespace cdnc::server {

class MetricsRegistry {
 public:
  //! Upper bounds of the duration histogram [s] (+Inf is implied).
  static constexpr std::array<double, 13> kBuckets = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025,
                                                      0.05,   0.1,   0.25,   0.5,   1,    2.5,
                                                      10};

  //! One finished request; `route` is the pattern it matched ("/api/runs/{id}"), not its path.
  void observe(const std::string& method, const std::string& route, int status, double seconds);

  //! The exposition text.
  std::string render(const RunCounts& runs, int open_streams, std::uint64_t substeps,
                     const SolveTimes& mpc_solves, const std::string& version) const;

  //! The Content-Type of render()'s text.
  static constexpr const char* kContentType = "text/plain; version=0.0.4; charset=utf-8";

 private:
  struct Histogram {
    std::array<std::uint64_t, kBuckets.size()> counts{};  ///< per bucket, not cumulative
    std::uint64_t count = 0;
    double sum = 0;
  };
  mutable std::mutex mutex_;
  std::map<std::tuple<std::string, std::string, int>, std::uint64_t> requests_;
  std::map<std::pair<std::string, std::string>, Histogram> durations_;
};

}  // namespace cdnc::server
