// /api/studies: queue a robustness study (docs/studies.md), list the studies, read one, cancel
// it, fetch its trial lines and paths, follow its event stream. The work is StudyManager's.
#include "api/api.hpp"
#include "api/views.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/integer.hpp"
#include "cdnc/io/json.hpp"
#include "cdnc/io/study_json.hpp"
#include "http/event_stream.hpp"
#include "jobs/study_manager.hpp"

#include <httplib.h>

#include <tuple>

namespace cdnc::server {
namespace {

using nlohmann::json;

//! The detail as served: as stored for a study from the store.
std::string detail_text(const StudyJob& job) {
  if (const StudyRecord* stored = job.stored()) return stored->detail;
  return served_text(study_detail(job, job.snapshot()));
}

//! What a study takes from a done run: its configuration and weights. A run of this process
//! has them in memory; one read back from the store has them in its stored detail document
//! (the same fields GET /api/runs/{id} serves), read and validated as a request's would be.
std::pair<Config, Weights> done_run_parameters(const Run& run, const std::string& id) {
  if (!run.stored()) {
    const RunSnapshot snapshot = run.snapshot();
    return {run.config(), *snapshot.weights};
  }
  const json detail = json::parse(run.stored()->detail);
  const json config = detail.value("config", json(nullptr));
  const json weights = detail.value("weights", json(nullptr));
  if (!config.is_object() || !weights.is_array()) {
    throw ConfigError("run", "run " + id + " is stored without its configuration and weights");
  }
  json request = config;
  request["weights"] = weights;
  const io::SimulateRequest parsed = io::simulate_request_from_json(request);
  return {parsed.config, *parsed.weights};
}


//! Whether a run's weights are those of its last sample of an on-line tuning (its kind tunes
//! on-line; the mpc entry of an on-line comparison runs untuned).
bool tuned_online(const Config& config) {
  return config.tuning.mode == TuningMode::online && config.controller.kind != ControllerKind::mpc;
}

//! `"run": ID` instead of `base`: that finished run's configuration and weights. A run tuned
//! on-line re-tunes each trial unless `"tune": false`, which is taken with a warning: its weights
//! are those of the run's last sample, and held fixed over the whole path they say little.
Study study_from_request(const json& doc, const RunManager& runs, std::optional<std::string>& source,
                         std::vector<Warning>& warnings) {
  // `run` is listed among the fields whether or not it is given.
  if (!doc.contains("run")) return io::study_from_json(doc, {"run"});
  if (doc.contains("base")) throw ConfigError("run", "give either base or run, not both");
  const json& ref = doc["run"];
  std::string id;
  if (ref.is_string()) {
    id = ref.get<std::string>();
  } else if (ref.is_number()) {
    id = std::to_string(io::read_integer(ref, "run", 1, io::kMaxExactInteger));
  } else {
    throw ConfigError("run", "run must be a run id (\"3\" or 3), got " + ref.dump());
  }
  const auto run = runs.find(id);
  if (!run) throw ConfigError("run", not_found_message("run", id));
  const JobStatus status = run->snapshot().status;
  if (status != JobStatus::done) {
    throw ConfigError("run", "run " + id + " is " + to_string(status) +
                                 ": a study takes the weights of a done run" +
                                 (is_final(status) ? "" : " (wait until it is done)"));
  }
  Study study = io::study_from_json(doc, {"run"}, /*base_optional=*/true);
  std::tie(study.base, study.weights) = done_run_parameters(*run, id);
  if (tuned_online(study.base)) {
    if (!doc.contains("tune")) {
      study.tune = true;
    } else if (!study.tune) {
      warnings.push_back(
          {"tune", "tune is false: each trial simulates run " + id +
                       "'s last weights, fixed over the whole path, but the run tuned its weights "
                       "on-line, sample by sample; these trials do not measure the tuned controller "
                       "(leave tune out, or true, to re-tune each trial as the run did)"});
    }
  }
  validate(study);
  source = id;
  return study;
}


}  // namespace

void install_study_routes(const AddRoute& add, const ApiContext& api) {
  RunManager& runs = api.runs;
  // Owned by the handlers: it lives as long as the routes (and while a run worker executes
  // one of its studies). Its studies are queued with the runs and kept in their store.
  StudyViews views{
      [](const StudyJob& job, const StudySnapshot& s) { return served_text(study_entry(job, s)); },
      [](const StudyJob& job, const StudySnapshot& s) { return served_text(study_detail(job, s)); }};
  auto studies = std::make_shared<StudyManager>(runs, api.store, std::move(views));

  add("POST", "/api/studies", [studies, &runs](const httplib::Request& req, httplib::Response& res) {
    std::optional<std::string> source;
    std::vector<Warning> warnings;
    const Study study = study_from_request(parse_body(req), runs, source, warnings);
    auto job = studies->submit(study, source, std::move(warnings));
    res.set_header("Location", "/api/studies/" + job->id());
    send_json(res, 201, {{"id", job->id()}, {"status", to_string(job->snapshot().status)}});
  });

  add("GET", "/api/studies", [studies](const httplib::Request&, httplib::Response& res) {
    json list = json::array();
    for (const auto& entry : studies->list()) {
      list.push_back(entry.live ? study_entry(*entry.live, entry.live->snapshot()) : json::parse(entry.entry));
    }
    send_json(res, 200, {{"studies", std::move(list)}});
  });

  add("GET", R"(/api/studies/([^/]+))", [studies](const httplib::Request& req, httplib::Response& res) {
    if (auto job = find_or_not_found(*studies, "study", req, res)) send_text(res, 200, detail_text(*job));
  });

  add("DELETE", R"(/api/studies/([^/]+))", [studies](const httplib::Request& req, httplib::Response& res) {
    auto job = find_or_not_found(*studies, "study", req, res);
    if (!job) return;
    if (!studies->cancel(job)) {
      send_status_conflict(res, "study", job->id(), to_string(job->snapshot().status),
                           "only a queued or running study can be cancelled");
      return;
    }
    send_text(res, 200, detail_text(*job));
  });

  add("GET", R"(/api/studies/([^/]+)/trials)", [studies](const httplib::Request& req, httplib::Response& res) {
    if (auto job = find_or_not_found(*studies, "study", req, res)) send_text(res, 200, job->trial_lines(), "application/x-ndjson");
  });

  add("GET", R"(/api/studies/([^/]+)/paths)", [studies](const httplib::Request& req, httplib::Response& res) {
    if (auto job = find_or_not_found(*studies, "study", req, res)) send_text(res, 200, job->paths_document());
  });

  add("GET", R"(/api/studies/([^/]+)/events)", {"last_event_id", "only"},
      [studies, &config = api.config, &open_streams = api.open_streams](const httplib::Request& req, httplib::Response& res) {
        auto job = find_or_not_found(*studies, "study", req, res);
        if (!job) return;
        const EventLog& log = job->events();
        serve_event_log(res, std::move(job), log, "study " + req.matches[1].str(),
                        resume_cursor(req), config, open_streams, status_only(req));
      });
}

}  // namespace cdnc::server
