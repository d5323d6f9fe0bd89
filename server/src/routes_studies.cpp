// /api/studies: robustness studies (README, "Robustness studies"). JSON through cdnc::io; the
// work in StudyManager.
#include "routes.hpp"
#include "timestamp.hpp"
#include "study_manager.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "cdnc/io/study_json.hpp"

#include <httplib.h>

#include <charconv>

namespace cdnc::server {
namespace {

using nlohmann::json;
using SystemClock = std::chrono::system_clock;

json study_entry(const StudyJob& job) {
  const StudySnapshot s = job.snapshot();
  const int trials = job.study().trials;
  return {{"id", s.id},
          {"status", to_string(s.status)},
          {"progress", static_cast<double>(s.completed) / trials},
          {"trials", trials},
          {"completed", s.completed},
          {"failed", s.failed},
          {"run", job.source_run() ? json(*job.source_run()) : json(nullptr)},
          {"created", timestamp_or_null(s.created)}};
}

json study_detail(const StudyJob& job) {
  json doc = study_entry(job);
  const StudySnapshot s = job.snapshot();
  const Study& study = job.study();
  json fields = json::array();
  for (const Variation& v : study.variations) fields.push_back(to_string(v.field));
  json failure = json::object();
  for (const FailureLimit& f : study.failure) failure[std::string(kMetricNames[f.metric])] = f.limit;
  doc["kind"] = to_string(study.base.controller.kind);
  doc["seed"] = study.seed;
  doc["tune"] = study.tune;
  doc["fields"] = std::move(fields);
  doc["failure"] = std::move(failure);
  doc["base"] = io::config_to_json(study.base);
  doc["weights"] = io::weights_to_json(study.weights);
  doc["started"] = timestamp_or_null(s.started);
  doc["finished"] = timestamp_or_null(s.finished);
  doc["error"] = s.error.empty() ? json(nullptr) : json(s.error);
  const auto summary = job.summary();
  doc["summary"] = summary ? json::parse(summary->dump()) : json(nullptr);
  return doc;
}

std::shared_ptr<StudyJob> find_study(const StudyManager& studies, const httplib::Request& req,
                                     httplib::Response& res) {
  const std::string id = req.matches[1];
  auto job = studies.find(id);
  if (!job) send_error(res, 404, "no study " + id);
  return job;
}

//! Last-Event-ID (or ?last_event_id=) as for runs: the last event the client has.
std::uint64_t resume_cursor(const httplib::Request& req) {
  std::string text, field;
  if (req.has_header("Last-Event-ID")) {
    text = req.get_header_value("Last-Event-ID");
    field = "Last-Event-ID";
  } else if (req.has_param("last_event_id")) {
    text = req.get_param_value("last_event_id");
    field = "last_event_id";
  } else {
    return 0;
  }
  std::uint64_t cursor = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, cursor);
  if (text.empty() || ec != std::errc() || ptr != end) {
    throw ConfigError(field, field + " must be a non-negative integer (an event id), got \"" + text + "\"");
  }
  return cursor;
}

//! `"run": ID` instead of `base`: that finished run's configuration and weights.
Study study_from_request(const json& doc, const RunManager& runs, std::optional<std::string>& source) {
  if (!doc.contains("run")) return io::study_from_json(doc);
  if (doc.contains("base")) throw ConfigError("run", "give either base or run, not both");
  const json& ref = doc["run"];
  std::string id;
  if (ref.is_string()) {
    id = ref.get<std::string>();
  } else if (ref.is_number_unsigned()) {
    id = std::to_string(ref.get<std::uint64_t>());
  } else {
    throw ConfigError("run", "run must be a run id (\"3\" or 3), got " + ref.dump());
  }
  const auto run = runs.find(id);
  if (!run) throw ConfigError("run", "run " + id + " does not exist (or is no longer kept)");
  const RunSnapshot snapshot = run->snapshot();
  if (snapshot.status != RunStatus::done || !snapshot.weights) {
    throw ConfigError("run", "run " + id + " is " + to_string(snapshot.status) +
                                 ": a study takes the weights of a finished (done) run");
  }
  Study study = io::study_from_json(doc, {"run"}, /*base_optional=*/true);
  study.base = run->config();
  study.weights = *snapshot.weights;
  validate(study);
  source = id;
  return study;
}

struct StudyStream {
  StudyStream(std::shared_ptr<StudyJob> j, std::uint64_t c, std::atomic<int>& open)
      : job(std::move(j)), cursor(c), open_streams(open) {
    ++open_streams;
  }
  ~StudyStream() { --open_streams; }
  StudyStream(const StudyStream&) = delete;
  StudyStream& operator=(const StudyStream&) = delete;
  std::shared_ptr<StudyJob> job;
  std::uint64_t cursor;
  std::atomic<int>& open_streams;
  std::chrono::steady_clock::time_point last_write;
};

}  // namespace

void install_study_routes(const AddRoute& add, RunManager& runs, const ServerConfig& config,
                          std::atomic<int>& open_streams) {
  // Owned by the handlers: it lives as long as the routes, and its destructor cancels the
  // studies and joins its worker.
  auto studies = std::make_shared<StudyManager>(config, runs.pool());

  add("POST", "/api/studies", [studies, &runs](const httplib::Request& req, httplib::Response& res) {
    std::optional<std::string> source;
    const Study study = study_from_request(parse_body(req), runs, source);
    auto job = studies->submit(study, source);
    res.set_header("Location", "/api/studies/" + job->id());
    send_json(res, 201, {{"id", job->id()}, {"status", to_string(job->snapshot().status)}});
  });

  add("GET", "/api/studies", [studies](const httplib::Request&, httplib::Response& res) {
    json list = json::array();
    for (const auto& job : studies->list()) list.push_back(study_entry(*job));
    send_json(res, 200, {{"studies", std::move(list)}});
  });

  add("GET", R"(/api/studies/([^/]+))", [studies](const httplib::Request& req, httplib::Response& res) {
    if (auto job = find_study(*studies, req, res)) send_json(res, 200, study_detail(*job));
  });

  add("DELETE", R"(/api/studies/([^/]+))", [studies](const httplib::Request& req, httplib::Response& res) {
    auto job = find_study(*studies, req, res);
    if (!job) return;
    if (!studies->cancel(job)) {
      const RunStatus status = job->snapshot().status;
      send_json(res, 409,
                {{"error", "study " + job->id() + " is already " + to_string(status)},
                 {"field", nullptr},
                 {"status", to_string(status)}});
      return;
    }
    send_json(res, 200, study_detail(*job));
  });

  add("GET", R"(/api/studies/([^/]+)/trials)", [studies](const httplib::Request& req, httplib::Response& res) {
    if (auto job = find_study(*studies, req, res)) {
      res.status = 200;
      res.set_content(job->trial_lines(), "application/x-ndjson");
    }
  });

  add("GET", R"(/api/studies/([^/]+)/paths)", [studies](const httplib::Request& req, httplib::Response& res) {
    if (auto job = find_study(*studies, req, res)) send_json(res, 200, job->paths());
  });

  add("GET", R"(/api/studies/([^/]+)/events)",
      [studies, &config, &open_streams](const httplib::Request& req, httplib::Response& res) {
        auto job = find_study(*studies, req, res);
        if (!job) return;
        auto state = std::make_shared<StudyStream>(job, resume_cursor(req), open_streams);
        state->last_write = std::chrono::steady_clock::now();
        res.set_header("Cache-Control", "no-cache");
        res.set_header("X-Accel-Buffering", "no");
        const auto poll = config.stream_poll;
        const auto keep_alive = config.keep_alive_interval;
        res.set_chunked_content_provider(
            "text/event-stream",
            [state, poll, keep_alive](std::size_t, httplib::DataSink& sink) {
              auto batch = state->job->events().read_after(state->cursor, poll);
              const auto now = std::chrono::steady_clock::now();
              if (!batch.text.empty()) {
                if (!sink.write(batch.text.data(), batch.text.size())) return false;
                state->cursor = batch.last_id;
                state->last_write = now;
              } else if (now - state->last_write >= keep_alive) {
                if (!sink.write(kKeepAliveComment.data(), kKeepAliveComment.size())) return false;
                state->last_write = now;
              }
              if (batch.finished) sink.done();
              return true;
            },
            [state](bool) {});
      });
}

}  // namespace cdnc::server
