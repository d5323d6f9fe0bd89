// GET /api/controllers: the controller kinds' catalogue (parameter names, units, defaults and
// PSO boxes), as the core's kind catalogue holds it.
#include "api/api.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"

#include <httplib.h>

namespace cdnc::server {

void install_controller_routes(const AddRoute& add) {
  add("GET", "/api/controllers", [](const httplib::Request&, httplib::Response& res) {
    send_json(res, 200, io::controllers_to_json());
  });
}

}  // namespace cdnc::server
