// GET /api/health (the service is up, and its version) and GET /api/config (the defaults of a
// controller kind or a path kind, the documents the dashboard's form starts from).
#include "api/api.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "cdnc/server/http_server.hpp"

#include <httplib.h>

namespace cdnc::server {

void install_config_routes(const AddRoute& add) {
  add("GET", "/api/health", [](const httplib::Request&, httplib::Response& res) {
    send_json(res, 200, {{"status", "ok"}, {"version", version()}});
  });

  // ?kind= a controller kind's defaults; ?trajectory=waypoints a waypoint path's fields (with
  // an example path: points are required, so there is no default one).
  add("GET", "/api/config", {"kind", "trajectory"}, [](const httplib::Request& req, httplib::Response& res) {
    const ControllerKind kind =
        req.has_param("kind") ? io::kind_from_string(req.get_param_value("kind"), "kind") : ControllerKind::cdnc;
    Config defaults = default_config(kind);
    if (req.has_param("trajectory")) {
      use_trajectory_kind(defaults, io::trajectory_kind_from_string(req.get_param_value("trajectory"), "trajectory"));
    }
    send_json(res, 200, io::config_to_json(defaults));
  });
}

}  // namespace cdnc::server
