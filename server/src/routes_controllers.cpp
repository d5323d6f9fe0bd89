// The controller kinds on the API: their catalogue, and a comparison of all of them on one
// configuration (one ordinary run per kind, linked as a group).
#include "routes.hpp"

#include "cdnc/io/json.hpp"

#include <httplib.h>

namespace cdnc::server {

void install_controller_routes(const AddRoute& add, RunManager& runs) {
  add("GET", "/api/controllers", [](const httplib::Request&, httplib::Response& res) {
    send_json(res, 200, io::controllers_to_json());
  });

  // Same body as POST /api/runs, minus the fields that belong to one kind.
  add("POST", "/api/compare", [&runs](const httplib::Request& req, httplib::Response& res) {
    const nlohmann::json doc = parse_body(req);
    const std::vector<Config> configs = io::compare_configs_from_json(doc, {"label", "realtime_factor"});
    const double factor = realtime_factor_from(doc, configs.front());
    const auto group = runs.submit_group(configs, factor, label_from(doc));
    nlohmann::json ids = nlohmann::json::array();
    for (const auto& run : group) ids.push_back(run->id());
    res.set_header("Location", "/api/runs?group=" + std::to_string(*group.front()->group()));
    send_json(res, 201, {{"group", *group.front()->group()}, {"runs", std::move(ids)}});
  });
}

}  // namespace cdnc::server
