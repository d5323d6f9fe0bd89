// POST /api/simulate: one closed-loop simulation with given weights, answered at once (no job,
// no store); its RK4 substeps count in /metrics beside the runs'. It counts as a run where a
// run is limited: its configuration passes the same validation and work caps (the MPC's
// O(H³) solve included, config.cpp), --max-runs-per-minute counts it (access.cpp), and at most
// --max-runs jobs compute at once, simulations included: a simulation takes one of the run
// workers' slots (RunManager::take_slot) while it computes on its request thread, waiting up to
// 2 s for one, and is a 503 with Retry-After when none came free.
#include "api/api.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "jobs/run_manager.hpp"

#include <httplib.h>

#include <chrono>
#include <memory>
#include <string>

namespace cdnc::server {

namespace {
//! How long a simulation waits for a worker slot before its 503.
constexpr std::chrono::milliseconds kSlotWait{2000};
}  // namespace

void install_simulate_route(const AddRoute& add, RunManager& runs) {
  add("POST", "/api/simulate", [&runs](const httplib::Request& req, httplib::Response& res) {
    const io::SimulateRequest request = io::simulate_request_from_json(parse_body(req));
    // One of the run workers' slots, held while it computes on this thread; a moment's wait
    // for one (a cancelled run lets go of its slot at the core's next check).
    const auto slot = runs.take_slot(kSlotWait);
    if (!slot) {
      res.set_header("Retry-After", std::to_string(kRetryAfterSeconds));
      send_error(res, 503, "every run worker is busy (--max-runs " + std::to_string(runs.config().max_concurrent_runs) +
                               "; a simulation takes one as a run does); try again later");
      return;
    }
    const auto result = simulate(request);
    if (result.samples.size() > 1) runs.add_substeps((result.samples.size() - 1) *
                                                 static_cast<std::uint64_t>(request.config.substeps));
    send_json(res, 200, io::result_to_json(request, result));
  });
}

}  // namespace cdnc::server
