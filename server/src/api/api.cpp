// The API's one registry (api.hpp): every resource's routes in one order, each guarded so that
// an exception becomes the status code it stands for, and the request fields runs share.
#include "api/api.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "jobs/run_manager.hpp"
#include "store/job_store.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

namespace cdnc::server {

namespace {

using io::json;
using Handler = ApiRoutes::Handler;

//! Maps a handler's exceptions to error documents: ConfigError → 400 naming the field.
Handler guarded(Handler handler, std::vector<std::string> query) {
  return [handler = std::move(handler), query = std::move(query)](const httplib::Request& req,
                                                                  httplib::Response& res) {
    try {
      refuse_unknown_parameters(req, query);
      handler(req, res);
    } catch (const ConfigError& e) {
      send_config_error(res, e);
    } catch (const json::exception& e) {
      // parse_document reports syntax errors as ConfigError; nlohmann throws out_of_range for
      // a number it cannot hold (1e999), which is malformed input all the same.
      send_error(res, 400, std::string("malformed JSON: ") + e.what());
    } catch (const QueueFull& e) {
      res.set_header("Retry-After", std::to_string(kRetryAfterSeconds));
      send_error(res, 503, e.what());
    } catch (const ShuttingDown& e) {
      res.set_header("Retry-After", std::to_string(kRetryAfterSeconds));
      send_error(res, 503, e.what());
    } catch (const StoreError& e) {
      spdlog::error("{} {}: {}", req.method, req.path, e.what());
      send_error(res, 503, e.what());
    } catch (const std::exception& e) {
      spdlog::error("{} {}: unexpected exception: {}", req.method, req.path, e.what());
      send_error(res, 500, kInternalErrorMessage);
    }
  };
}

}  // namespace

std::shared_ptr<const ApiRoutes> install_api(httplib::Server& http, const ApiContext& context,
                                             const std::function<void(const AddRoute&)>& own_routes) {
  auto api = std::make_shared<ApiRoutes>();
  const AddRoute add{[&http, api](const char* method, const std::string& pattern,
                                   std::vector<std::string> query, Handler handler) {
    api->add(http, method, pattern, guarded(std::move(handler), std::move(query)));
  }};
  install_config_routes(add);
  install_path_routes(add);
  install_simulate_route(add, context.runs);
  install_run_routes(add, context);
  install_controller_routes(add);
  install_compare_route(add, context.runs);
  install_study_routes(add, context);
  install_optimizer_routes(add, context);
  install_metrics_route(*api, http, context);
  install_docs_routes(*api, http, context.config.web_root);
  if (own_routes) own_routes(add);
  install_unmatched(http, api);
  return api;
}

std::string label_from(const json& doc) {
  const auto it = doc.find("label");
  if (it == doc.end()) return {};
  const std::string rule = "label must be a string of 1 to " + std::to_string(kMaxLabelBytes) +
                           " bytes without control characters";
  if (!it->is_string()) throw ConfigError("label", rule + ", got " + it->dump());
  const std::string label = it->get<std::string>();
  if (label.empty() || label.size() > kMaxLabelBytes) {
    throw ConfigError("label", rule + ", got " + std::to_string(label.size()) + " bytes");
  }
  for (unsigned char c : label) {
    if (c < 0x20 || c == 0x7f) throw ConfigError("label", rule + ", got " + it->dump());
  }
  return label;
}

double realtime_factor_from(const json& doc, const Config& config) {
  double factor = 0;
  if (auto it = doc.find("realtime_factor"); it != doc.end()) {
    if (!it->is_number()) {
      throw ConfigError("realtime_factor",
                        "realtime_factor must be a number, got " + it->dump());
    }
    factor = it->get<double>();
  }
  validate_realtime_factor(factor, config);
  return factor;
}

}  // namespace cdnc::server
