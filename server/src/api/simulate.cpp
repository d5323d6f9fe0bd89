// POST /api/simulate: one closed-loop simulation with given weights, answered at once (no job,
// no store); its RK4 substeps count in /metrics beside the runs'.
#include "api/api.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "jobs/run_manager.hpp"

#include <httplib.h>

namespace cdnc::server {

void install_simulate_route(const AddRoute& add, RunManager& runs) {
  add("POST", "/api/simulate", [&runs](const httplib::Request& req, httplib::Response& res) {
    const io::SimulateRequest request = io::simulate_request_from_json(parse_body(req));
    const auto result = io::run(request);
    if (result.samples.size() > 1) runs.add_substeps((result.samples.size() - 1) *
                                                 static_cast<std::uint64_t>(request.config.substeps));
    send_json(res, 200, io::result_to_json(request, result));
  });
}

}  // namespace cdnc::server
