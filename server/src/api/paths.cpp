// POST /api/paths/preview: the reference path of a configuration and its feasibility warnings,
// without a run, so the dashboard draws the server's own reference (not a copy of it).
#include "api/api.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"

#include <httplib.h>

namespace cdnc::server {

void install_path_routes(const AddRoute& add) {
  // The reference of a configuration (usually just its trajectory) and its warnings, no run.
  add("POST", "/api/paths/preview", [](const httplib::Request& req, httplib::Response& res) {
    send_json(res, 200, io::path_preview_to_json(io::config_from_json(parse_body(req))));
  });
}

}  // namespace cdnc::server
