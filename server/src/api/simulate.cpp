// POST /api/simulate: one closed-loop simulation with given weights, answered at once (no job,
// no store); its RK4 substeps count in /metrics beside the runs'. It counts as a run where a
// run is limited: its configuration passes the same validation and work caps (the MPC's
// O(H³) solve included, config.cpp), --max-runs-per-minute counts it (access.cpp), and at most
// --max-runs simulations compute at once (beyond, 503 with Retry-After).
#include "api/api.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "jobs/run_manager.hpp"

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <memory>

namespace cdnc::server {

void install_simulate_route(const AddRoute& add, RunManager& runs, int slots) {
  auto busy = std::make_shared<std::atomic<int>>(0);
  add("POST", "/api/simulate", [&runs, busy, slots](const httplib::Request& req, httplib::Response& res) {
    const io::SimulateRequest request = io::simulate_request_from_json(parse_body(req));
    if (busy->fetch_add(1) >= std::max(1, slots)) {
      busy->fetch_sub(1);
      res.set_header("Retry-After", std::to_string(kRetryAfterSeconds));
      send_error(res, 503, "every simulation slot is busy (--max-runs " + std::to_string(slots) + "); try again later");
      return;
    }
    struct Release {
      std::atomic<int>& count;
      ~Release() { count.fetch_sub(1); }
    } release{*busy};
    const auto result = io::run(request);
    if (result.samples.size() > 1) runs.add_substeps((result.samples.size() - 1) *
                                                 static_cast<std::uint64_t>(request.config.substeps));
    send_json(res, 200, io::result_to_json(request, result));
  });
}

}  // namespace cdnc::server
