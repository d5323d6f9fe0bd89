// POST /api/simulate: one closed-loop simulation with given weights, answered at once (no job,
// no store); its RK4 substeps count in /metrics beside the runs'. It counts as a run where a
// run is limited: its configuration passes the same validation and work caps (the MPC's
// O(H³) solve included, config.cpp), --max-runs-per-minute counts it (access.cpp), and at most
// --max-runs jobs compute at once, simulations included: a simulation takes one of the run
// workers' slots (RunManager::take_slot) while it computes on its request thread, waiting up to
// 2 s for one, and is a 503 with Retry-After when none came free. It has a deadline,
// --simulate-timeout (60 s): past it, or once the server is stopping, the core stops at its
// next sample and the answer is a 503 naming the limit.
#include "api/api.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "jobs/run_manager.hpp"

#include <httplib.h>

#include <chrono>
#include <memory>
#include <sstream>
#include <string>

namespace cdnc::server {

namespace {
//! How long a simulation waits for a worker slot before its 503.
constexpr std::chrono::milliseconds kSlotWait{2000};

//! "60 s", "0.5 s".
std::string format_seconds(std::chrono::milliseconds duration) {
  std::ostringstream out;
  out << std::chrono::duration<double>(duration).count() << " s";
  return out.str();
}
}  // namespace

void install_simulate_route(const AddRoute& add, RunManager& runs) {
  add("POST", "/api/simulate", [&runs](const httplib::Request& req, httplib::Response& res) {
    io::SimulateRequest request = io::simulate_request_from_json(parse_body(req));
    // One of the run workers' slots, held while it computes on this thread; a moment's wait
    // for one (a cancelled run lets go of its slot at the core's next check).
    const auto slot = runs.take_slot(kSlotWait);
    if (!slot) {
      res.set_header("Retry-After", std::to_string(kRetryAfterSeconds));
      send_error(res, 503, "every run worker is busy (--max-runs " + std::to_string(runs.config().max_concurrent_runs) +
                               "; a simulation takes one as a run does); try again later");
      return;
    }
    const auto deadline = std::chrono::steady_clock::now() + runs.config().simulate_timeout;
    request.stop = [&runs, deadline] { return std::chrono::steady_clock::now() >= deadline || runs.stopping(); };
    const auto result = simulate(request);
    if (result.samples.size() > 1) runs.add_substeps((result.samples.size() - 1) *
                                                 static_cast<std::uint64_t>(request.config.substeps));
    if (result.outcome == Outcome::cancelled) {
      const std::string taken = std::to_string(result.samples.size()) + " samples";
      send_error(res, 503, runs.stopping()
                               ? "the server is stopping; the simulation ended after " + taken
                               : "the simulation passed its deadline (--simulate-timeout " +
                                     format_seconds(runs.config().simulate_timeout) + ") after " + taken +
                                     ": shorten trajectory.duration (kind mpc: or tuning.horizon, "
                                     "controller.mpc.max_iterations), or run it with `cdnc simulate`, "
                                     "which has no deadline");
      return;
    }
    send_json(res, 200, io::result_to_json(request, result));
  });
}

}  // namespace cdnc::server
