// GET /metrics (metrics.hpp): the request counters and histograms, the run gauges, and the route
// that renders them when scraped.
#include "api/metrics.hpp"

#include "api/api.hpp"
#include "cdnc/server/http_server.hpp"
#include "jobs/run_manager.hpp"

#include <httplib.h>

#include <algorithm>
#include <cstdio>

namespace cdnc::server {

namespace {

//! A label value with \, " and newline escaped.
std::string escaped(const std::string& value) {
  std::string out;
  for (char c : value) {
    if (c == '\\' || c == '"') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", value);
  return text;
}

//! One histogram's _bucket, _sum and _count lines (`counts` per bucket, not cumulative).
template <std::size_t N>
void append_histogram(std::string& out, const std::string& name, const std::string& labels,
                      const std::array<double, N>& buckets, const std::array<std::uint64_t, N>& counts,
                      std::uint64_t count, double sum) {
  const std::string prefix = labels.empty() ? "" : labels + ",";
  const std::string braces = labels.empty() ? "" : "{" + labels + "}";
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i < N; ++i) {
    cumulative += counts[i];
    out += name + "_bucket{" + prefix + "le=\"" + number(buckets[i]) + "\"} " +
           std::to_string(cumulative) + "\n";
  }
  out += name + "_bucket{" + prefix + "le=\"+Inf\"} " + std::to_string(count) + "\n";
  out += name + "_sum" + braces + " " + number(sum) + "\n";
  out += name + "_count" + braces + " " + std::to_string(count) + "\n";
}

}  // namespace

void MetricsRegistry::observe(const std::string& method, const std::string& route, int status,
                      double seconds) {
  std::lock_guard lock(mutex_);
  ++requests_[{method, route, status}];
  Histogram& h = durations_[{method, route}];
  const auto bucket = std::lower_bound(kBuckets.begin(), kBuckets.end(), seconds);
  if (bucket != kBuckets.end()) ++h.counts[static_cast<std::size_t>(bucket - kBuckets.begin())];
  ++h.count;
  h.sum += seconds;
}

std::string MetricsRegistry::render(const RunCounts& runs, int open_streams, std::uint64_t substeps,
                                   const SolveTimes& mpc_solves, const std::string& version) const {
  std::string out;
  out += "# HELP cdnc_runs Tuning runs kept, by status.\n# TYPE cdnc_runs gauge\n";
  for (const auto& [status, count] : runs.by_status) {
    out += "cdnc_runs{status=\"" + escaped(status) + "\"} " + std::to_string(count) + "\n";
  }
  out += "# HELP cdnc_run_queue_depth Runs waiting for a worker.\n"
         "# TYPE cdnc_run_queue_depth gauge\n"
         "cdnc_run_queue_depth " + std::to_string(runs.queued) + "\n";
  out += "# HELP cdnc_event_streams_open Server-sent event streams being served.\n"
         "# TYPE cdnc_event_streams_open gauge\n"
         "cdnc_event_streams_open " + std::to_string(open_streams) + "\n";
  out += "# HELP cdnc_plant_substeps_total RK4 substeps integrated (plant and prediction model) "
         "by tuning runs and simulations since the server started.\n"
         "# TYPE cdnc_plant_substeps_total counter\n"
         "cdnc_plant_substeps_total " + std::to_string(substeps) + "\n";
  out += "# HELP cdnc_mpc_solve_seconds Wall time of each MPC solve (one a sample of a "
         "controller.kind mpc run).\n# TYPE cdnc_mpc_solve_seconds histogram\n";
  append_histogram(out, "cdnc_mpc_solve_seconds", "", SolveTimes::kBuckets, mpc_solves.counts,
                   mpc_solves.count, mpc_solves.sum);
  out += "# HELP cdnc_build_info The server's version.\n# TYPE cdnc_build_info gauge\n"
         "cdnc_build_info{version=\"" + escaped(version) + "\"} 1\n";

  std::lock_guard lock(mutex_);
  out += "# HELP cdnc_http_requests_total HTTP requests answered, by method, route pattern and "
         "status.\n# TYPE cdnc_http_requests_total counter\n";
  for (const auto& [key, count] : requests_) {
    const auto& [method, route, status] = key;
    out += "cdnc_http_requests_total{method=\"" + escaped(method) + "\",route=\"" +
           escaped(route) + "\",status=\"" + std::to_string(status) + "\"} " +
           std::to_string(count) + "\n";
  }
  out += "# HELP cdnc_http_request_duration_seconds Time from a request's arrival to the end of "
         "its response (an event stream's whole life), by method and route pattern.\n"
         "# TYPE cdnc_http_request_duration_seconds histogram\n";
  for (const auto& [key, h] : durations_) {
    const std::string labels =
        "method=\"" + escaped(key.first) + "\",route=\"" + escaped(key.second) + "\"";
    append_histogram(out, "cdnc_http_request_duration_seconds", labels, kBuckets, h.counts, h.count, h.sum);
  }
  return out;
}

void install_metrics_route(ApiRoutes& routes, httplib::Server& http, const ApiContext& api) {
  routes.add(http, "GET", "/metrics",
             [&runs = api.runs, &metrics = api.metrics, &open_streams = api.open_streams](
                 const httplib::Request&, httplib::Response& res) {
               res.set_content(metrics.render(runs.counts(), open_streams.load(), runs.substeps(),
                                              runs.solve_times(), version()),
                               MetricsRegistry::kContentType);
             });
}

}  // namespace cdnc::server
