#pragma once
// The REST API (private to cdnc_server): one file per resource, each installing its routes.
//
//  - runs.cpp (/api/runs), compare.cpp (/api/compare), studies.cpp (/api/studies),
//    controllers.cpp (/api/controllers), config.cpp (/api/health, /api/config),
//    paths.cpp (/api/paths/preview), simulate.cpp (/api/simulate), metrics.cpp (/metrics),
//    optimizers.cpp (/api/optimizers),
//    docs.cpp (/api/openapi.json, /api/docs and the static files).
//  - A route maps a request to the job managers' calls and their errors to status codes; every
//    JSON conversion goes through cdnc::io and views.hpp, every answer through http/routing.hpp.
//  - install_api() registers them in one order, then the /api catch-alls: ApiRoutes stays the
//    one registry.

#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cdnc/config.hpp"
#include "cdnc/server/server_config.hpp"
#include "http/routing.hpp"

namespace httplib {
class Server;
}

namespace cdnc::server {

class RunManager;
class MetricsRegistry;
class JobStore;

//! What the routes work with; every reference outlives the routes.
struct ApiContext {
  RunManager& runs;
  JobStore& store;  ///< where runs and studies are kept
  const ServerConfig& config;
  std::atomic<int>& open_streams;  ///< event streams and long polls being served
  const MetricsRegistry& metrics;
};

//! Registers every route of the API and the catch-alls that answer 405 or 404 under /api.
//! `own_routes` adds the assembly's routes (the session's, which answer from access control)
//! into the same registry, before the catch-alls.
std::shared_ptr<const ApiRoutes> install_api(httplib::Server& http, const ApiContext& api,
                                             const std::function<void(const AddRoute&)>& own_routes = {});

// One per resource file.
void install_config_routes(const AddRoute& add);
void install_path_routes(const AddRoute& add);
//! `slots`: simulations computed at once at most (--max-runs); beyond, 503 with Retry-After.
void install_simulate_route(const AddRoute& add, RunManager& runs);
void install_run_routes(const AddRoute& add, const ApiContext& api);
void install_controller_routes(const AddRoute& add);
void install_compare_route(const AddRoute& add, RunManager& runs);
//! The study manager lives as long as the routes.
void install_study_routes(const AddRoute& add, const ApiContext& api);
//! /api/optimizers: optimiser comparisons run as work in the runs' queue (kept in memory).
void install_optimizer_routes(const AddRoute& add, const ApiContext& api);
//! /metrics is not guarded: it takes any query, as Prometheus scrapers may add one.
void install_metrics_route(ApiRoutes& routes, httplib::Server& http, const ApiContext& api);
//! /api/openapi.json and /api/docs from the web root (404 naming the file if missing).
void install_docs_routes(ApiRoutes& routes, httplib::Server& http, const std::string& web_root);
//! The dashboard's files at `/`, the user guide at /docs, the example routes at /examples, or a
//! placeholder page when the web root has no dashboard. After install_api().
void install_static_files(httplib::Server& http, const std::string& web_root);

//! `label` of a run request: at most kMaxLabelBytes bytes of UTF-8 without control characters,
//! not empty; "" when absent. ConfigError (field `label`) otherwise.
inline constexpr std::size_t kMaxLabelBytes = 64;
std::string label_from(const nlohmann::json& doc);

//! `realtime_factor` of a run request (0 when absent), validated against the configuration.
double realtime_factor_from(const nlohmann::json& doc, const Config& config);

}  // namespace cdnc::server
