// POST /api/compare: every controller kind on one configuration, as one ordinary run per kind
// linked as a compare group (GET /api/runs?group= lists them).
#include "api/api.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "jobs/run_manager.hpp"

#include <httplib.h>

namespace cdnc::server {

void install_compare_route(const AddRoute& add, RunManager& runs) {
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
