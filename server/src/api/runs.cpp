// /api/runs: queue a tuning run, list the runs page by page, read one (or long-poll it until it
// ends), cancel it, fetch its result and CSV, follow its event stream. The work is RunManager's.
#include "api/api.hpp"
#include "api/views.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "http/connection_server.hpp"
#include "http/event_stream.hpp"
#include "integers.hpp"
#include "jobs/run_manager.hpp"

#include <httplib.h>

namespace cdnc::server {

namespace {

using io::json;

//! A long poll (GET /api/runs/{id}?wait=) waits on the StreamLoop as a stream does (on the TLS
//! transport it holds a thread) and counts against --max-streams as a stream does. `wait` is at
//! most this many seconds.
constexpr std::uint64_t kMaxWaitSeconds = 60;

//! GET /api/runs pages: this many runs unless ?limit= says otherwise, and at most kMaxPageSize.
constexpr std::uint64_t kDefaultPageSize = 100;
constexpr std::uint64_t kMaxPageSize = 1000;

//! Answers 409 unless the run is done; returns its result (document or CSV) otherwise.
std::optional<std::string> finished_result(const Run& run, httplib::Response& res, bool csv) {
  auto result = csv ? run.result_csv() : run.result_document();
  if (!result) {
    send_status_conflict(res, "run", run.id(), to_string(run.snapshot().status),
                         "a result exists only once it is done");
  }
  return result;
}

//! What GET /api/runs selects: a page of at most `limit` runs with ids below `before` (0: from
//! the newest), of one compare group or one label if given.
struct RunQuery {
  std::uint64_t limit = kDefaultPageSize;
  std::uint64_t before = 0;
  std::optional<std::uint64_t> group;
  std::optional<std::string> label;
};

RunQuery run_query(const httplib::Request& req) {
  RunQuery query;
  if (req.has_param("group")) {
    const std::string text = req.get_param_value("group");
    query.group = parse_unsigned(text);
    if (!query.group || *query.group == 0) {
      throw ConfigError("group", "group must be a compare group id (a positive integer), got \"" + text + "\"");
    }
  }
  if (req.has_param("label")) query.label = req.get_param_value("label");
  query.limit = query_integer(req, "limit", kDefaultPageSize, 1, kMaxPageSize);
  query.before = query_integer(req, "before", 0, 1, UINT64_MAX);
  return query;
}

//! {"runs": [summary…], "next_before": id or null}. One more than asked tells whether there is
//! a next page. A filter reads on through the pages until it has that many of the runs it
//! selects (or there are no more).
json runs_page(const RunManager& runs, RunQuery query) {
  const bool filtered = query.group || query.label;
  json list = json::array();
  for (;;) {
    const auto page = runs.page(query.before, static_cast<std::size_t>(query.limit) + 1);
    std::string last_id;
    for (const auto& entry : page) {
      json summary = entry.live ? run_summary(*entry.live) : json::parse(entry.summary);
      last_id = summary["id"].get<std::string>();
      if (query.group && summary.value("group", json(nullptr)) != json(*query.group)) continue;
      if (query.label && summary.value("label", json(nullptr)) != json(*query.label)) continue;
      list.push_back(std::move(summary));
    }
    if (!filtered || list.size() > query.limit || page.size() <= query.limit) break;
    query.before = std::stoull(last_id);
  }
  const bool has_more = list.size() > query.limit;
  if (has_more) list.erase(list.begin() + static_cast<std::ptrdiff_t>(query.limit), list.end());
  json next = nullptr;
  if (has_more && !list.empty()) next = list.back()["id"];
  return {{"runs", std::move(list)}, {"next_before", std::move(next)}};
}

}  // namespace

void install_run_routes(const AddRoute& add, const ApiContext& api) {
  RunManager& runs = api.runs;
  add("POST", "/api/runs", [&runs](const httplib::Request& req, httplib::Response& res) {
    const json doc = parse_body(req);
    const Config run_config = io::config_from_json(doc, {"label", "realtime_factor"});
    validate_for_tuning(run_config);
    const double factor = realtime_factor_from(doc, run_config);
    auto run = runs.submit(run_config, factor, label_from(doc));
    res.set_header("Location", "/api/runs/" + run->id());
    send_json(res, 201, {{"id", run->id()}, {"status", to_string(run->snapshot().status)}});
  });

  add("GET", "/api/runs", {"before", "group", "label", "limit"},
      [&runs](const httplib::Request& req, httplib::Response& res) {
        send_json(res, 200, runs_page(runs, run_query(req)));
      });

  // ?wait=S: a long poll that answers once the run has reached a final status, or after S
  // seconds, whichever comes first (the document says which by its status).
  add("GET", R"(/api/runs/([^/]+))", {"wait"},
      [&runs, &config = api.config, &open_streams = api.open_streams](const httplib::Request& req, httplib::Response& res) {
        const std::uint64_t wait = query_integer(req, "wait", 0, 0, kMaxWaitSeconds);
        auto run = find_or_not_found(runs, "run", req, res);
        if (!run) return;
        if (wait > 0 && !is_final(run->snapshot().status)) {
          if (!take_stream_slot(res, config, open_streams)) return;
          const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(wait);
          const EventLog& log = run->events();
          // The plain transport: the StreamLoop answers once the log closes, without a thread.
          // (A HEAD gets no body to wait for.)
          if (req.method != "HEAD") {
            StreamSpec spec;
            spec.hold = hold_stream_slot(run, open_streams);
            spec.log = &log;
            spec.name = "run " + run->id() + " (long poll)";
            spec.until = until;
            spec.answer = [run] { return served_text(run_detail(*run)); };
            if (hand_long_poll_to_loop(res, spec, "application/json")) return;
            spec = {};  // the slot is taken again below
            ++open_streams;
          }
          struct Slot {
            std::atomic<int>& open;
            ~Slot() { --open; }
          } slot{open_streams};
          // The log closes with the final status (and at shutdown, which cancels every run).
          log.wait_closed(until);
        }
        send_json(res, 200, run_detail(*run));
      });

  add("DELETE", R"(/api/runs/([^/]+))",
      [&runs](const httplib::Request& req, httplib::Response& res) {
        auto run = find_or_not_found(runs, "run", req, res);
        if (!run) return;
        if (!runs.cancel(run)) {
          send_status_conflict(res, "run", run->id(), to_string(run->snapshot().status),
                               "only a queued or running run can be cancelled");
          return;
        }
        send_json(res, 200, run_detail(*run));
      });

  add("GET", R"(/api/runs/([^/]+)/result)",
      [&runs](const httplib::Request& req, httplib::Response& res) {
        auto run = find_or_not_found(runs, "run", req, res);
        if (!run) return;
        if (auto result = finished_result(*run, res, false)) {
          res.set_content(*result, "application/json");
        }
      });

  add("GET", R"(/api/runs/([^/]+)/result\.csv)",
      [&runs](const httplib::Request& req, httplib::Response& res) {
        auto run = find_or_not_found(runs, "run", req, res);
        if (!run) return;
        if (auto csv = finished_result(*run, res, true)) {
          res.set_header("Content-Disposition",
                         "attachment; filename=\"cdnc-run-" + run->id() + ".csv\"");
          res.set_content(*csv, "text/csv");
        }
      });

  add("GET", R"(/api/runs/([^/]+)/events)", {"last_event_id", "only"},
      [&runs, &config = api.config, &open_streams = api.open_streams](const httplib::Request& req,
                                                                      httplib::Response& res) {
        auto run = find_or_not_found(runs, "run", req, res);
        if (!run) return;
        const EventLog& log = run->events();
        serve_event_log(res, std::move(run), log, "run " + req.matches[1].str(), resume_cursor(req),
                        config, open_streams, status_only(req));
      });
}

}  // namespace cdnc::server
