// The REST API of cdnc-server. Every JSON conversion goes through cdnc::io; this file only maps
// requests to RunManager calls and errors to status codes.
#include "routes.hpp"
#include "timestamp.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "cdnc/server/http_server.hpp"
#include "run_store.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <regex>

namespace cdnc::server {

namespace {

using io::json;
using SystemClock = std::chrono::system_clock;

json optional_number(const std::optional<double>& value) {
  return value ? io::number_or_null(*value) : json(nullptr);
}

json optional_metrics(const std::optional<Metrics>& metrics) {
  return metrics ? io::metrics_to_json(*metrics) : json(nullptr);
}

json optional_group(const Run& run) {
  return run.group() ? json(*run.group()) : json(nullptr);
}

json optional_label(const Run& run) { return run.label().empty() ? json(nullptr) : json(run.label()); }

}  // namespace

json run_summary(const Run& run) {
  if (const RunRecord* stored = run.stored()) return json::parse(stored->summary);
  const RunSnapshot s = run.snapshot();
  return {{"id", s.id},
          {"status", to_string(s.status)},
          {"progress", s.progress},
          {"mse", optional_number(s.mse)},
          {"created", timestamp_or_null(s.created)},
          {"kind", to_string(run.kind())},
          {"group", optional_group(run)},
          {"label", optional_label(run)},
          {"metrics", optional_metrics(s.metrics)}};
}

json run_detail(const Run& run) {
  if (const RunRecord* stored = run.stored()) return json::parse(stored->detail);
  const RunSnapshot s = run.snapshot();
  json doc{{"id", s.id},
           {"status", to_string(s.status)},
           {"progress", s.progress},
           {"config", io::config_to_json(run.config())},
           {"realtime_factor", run.realtime_factor()},
           {"mse", optional_number(s.mse)},
           {"weights", nullptr},
           {"kind", to_string(run.kind())},
           {"group", optional_group(run)},
           {"label", optional_label(run)},
           {"metrics", optional_metrics(s.metrics)},
           {"outcome", s.outcome ? json(to_string(*s.outcome)) : json(nullptr)},
           {"created", timestamp_or_null(s.created)},
           {"started", timestamp_or_null(s.started)},
           {"finished", timestamp_or_null(s.finished)},
           {"warnings", io::warnings_to_json(s.warnings)}};
  if (s.weights) doc["weights"] = io::weights_to_json(*s.weights);
  if (!s.error.empty()) doc["error"] = s.error;
  return doc;
}

namespace {

//! The id in the path, or a 404 already written.
std::shared_ptr<Run> find_run(const RunManager& runs, const httplib::Request& req,
                              httplib::Response& res) {
  const std::string id = req.matches[1];
  auto run = runs.find(id);
  if (!run) send_not_found(res, "run", id);
  return run;
}

//! Answers 409 unless the run is done; returns its result (document or CSV) otherwise.
std::optional<std::string> finished_result(const Run& run, httplib::Response& res, bool csv) {
  auto result = csv ? run.result_csv() : run.result_document();
  if (!result) {
    send_status_conflict(res, "run", run.id(), run.snapshot().status,
                         "a result exists only once it is done");
  }
  return result;
}

}  // namespace

std::string not_found_message(const std::string& what, const std::string& id) {
  return "no " + what + " with id \"" + id + "\" (unknown, or dropped)";
}

void send_not_found(httplib::Response& res, const std::string& what, const std::string& id) {
  send_error(res, 404, not_found_message(what, id));
}

void send_status_conflict(httplib::Response& res, const std::string& what, const std::string& id,
                          RunStatus status, const std::string& rule) {
  send_json(res, 409,
            {{"error", what + " " + id + " is " + to_string(status) + ": " + rule},
             {"field", nullptr},
             {"status", to_string(status)}});
}

std::string label_from(const json& doc) {
  const auto it = doc.find("label");
  if (it == doc.end()) return {};
  const std::string rule = "label must be a string of 1 to " + std::to_string(kMaxLabelBytes) +
                           " bytes without control characters";
  if (!it->is_string()) throw ConfigError("label", rule + ", got " + it->dump());
  const std::string label = it->get<std::string>();
  if (label.empty() || label.size() > kMaxLabelBytes) {
    throw ConfigError("label", rule + ", got " + std::to_string(label.size()) + " bytes");
  }
  for (unsigned char c : label) {
    if (c < 0x20 || c == 0x7f) throw ConfigError("label", rule + ", got " + it->dump());
  }
  return label;
}

namespace {

//! GET /api/runs pages: this many runs unless ?limit= says otherwise, and at most kMaxPageSize.
constexpr std::uint64_t kDefaultPageSize = 100;
constexpr std::uint64_t kMaxPageSize = 1000;

//! A query parameter that must be an integer in [min, max]; `fallback` when absent.
std::uint64_t query_integer(const httplib::Request& req, const std::string& name,
                            std::uint64_t fallback, std::uint64_t min, std::uint64_t max) {
  if (!req.has_param(name)) return fallback;
  const std::string text = req.get_param_value(name);
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end || value < min || value > max) {
    throw ConfigError(name, name + " must be an integer in [" + std::to_string(min) + ", " +
                                std::to_string(max) + "], got \"" + text + "\"");
  }
  return value;
}

using Handler = ApiRoutes::Handler;

//! `?group=G` of GET /api/runs: a positive integer, or none.
std::optional<std::uint64_t> group_filter(const httplib::Request& req) {
  if (!req.has_param("group")) return std::nullopt;
  const std::string text = req.get_param_value("group");
  std::uint64_t group = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, group);
  if (text.empty() || ec != std::errc() || ptr != end || group == 0) {
    throw ConfigError("group", "group must be a compare group id (a positive integer), got \"" + text + "\"");
  }
  return group;
}

//! A 400 naming the first query parameter the route does not take, as an unknown body field is.
void refuse_unknown_parameters(const httplib::Request& req, const std::vector<std::string>& known) {
  for (const auto& [name, value] : req.params) {
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    throw ConfigError(name, "unknown query parameter " + name + " (" +
                                (known.empty() ? std::string("this endpoint takes none")
                                               : "known here: " + list) +
                                ")");
  }
}

//! Maps a handler's exceptions to error documents: ConfigError → 400 naming the field.
Handler guarded(Handler handler, std::vector<std::string> query) {
  return [handler = std::move(handler), query = std::move(query)](const httplib::Request& req,
                                                                  httplib::Response& res) {
    try {
      refuse_unknown_parameters(req, query);
      handler(req, res);
    } catch (const ConfigError& e) {
      send_config_error(res, e);
    } catch (const json::exception& e) {
      // parse_document reports syntax errors as ConfigError; nlohmann throws out_of_range for
      // a number it cannot hold (1e999), which is malformed input all the same.
      send_error(res, 400, std::string("malformed JSON: ") + e.what());
    } catch (const QueueFull& e) {
      res.set_header("Retry-After", std::to_string(kRetryAfterSeconds));
      send_error(res, 503, e.what());
    } catch (const ShuttingDown& e) {
      res.set_header("Retry-After", std::to_string(kRetryAfterSeconds));
      send_error(res, 503, e.what());
    } catch (const StoreError& e) {
      spdlog::error("{} {}: {}", req.method, req.path, e.what());
      send_error(res, 503, e.what());
    } catch (const std::exception& e) {
      spdlog::error("{} {}: unexpected exception: {}", req.method, req.path, e.what());
      send_error(res, 500, kInternalErrorMessage);
    }
  };
}

void stream_events(const httplib::Request& req, httplib::Response& res, const RunManager& runs,
                   const ServerConfig& config, std::atomic<int>& open_streams) {
  auto run = find_run(runs, req, res);
  if (!run) return;
  const EventLog& log = run->events();
  serve_event_log(res, std::move(run), log, "run " + req.matches[1].str(), resume_cursor(req),
                  config, open_streams, status_only(req));
}

}  // namespace

void send_json(httplib::Response& res, int status, const json& body) {
  res.status = status;
  // Strings echo the request (paths, header values, keys): replace what is not UTF-8 rather
  // than throw while answering.
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

namespace {

//! Whether a POST body of this Content-Type is read as JSON text: none, JSON (application/json
//! or a +json type), or form-encoded, which is how `curl -d` and urllib send JSON text unless
//! told otherwise (the text is not form fields, and is never decoded as such).
bool accepted_content_type(const std::string& header) {
  std::string type = header.substr(0, header.find(';'));
  type.erase(0, type.find_first_not_of(" \t"));
  type.erase(type.find_last_not_of(" \t") + 1);
  std::transform(type.begin(), type.end(), type.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const std::string suffix = "+json";
  return type.empty() || type == "application/json" || type == "application/x-www-form-urlencoded" ||
         (type.rfind("application/", 0) == 0 && type.size() > suffix.size() &&
          type.compare(type.size() - suffix.size(), suffix.size(), suffix) == 0);
}

//! A POST route: reads the body itself, so that httplib neither parses a form-encoded body into
//! query parameters nor caps it at its own 8 KiB form limit (CPPHTTPLIB_FORM_URL_ENCODED_
//! PAYLOAD_MAX_LENGTH); --max-body-bytes (set_payload_max_length) is the only limit.
httplib::Server::HandlerWithContentReader with_body(ApiRoutes::Handler handler) {
  return [handler = std::move(handler)](const httplib::Request& req, httplib::Response& res,
                                        const httplib::ContentReader& read) {
    std::string body;
    const auto append = [&body](const char* data, std::size_t n) {
      body.append(data, n);
      return true;
    };
    const std::string type = req.get_header_value("Content-Type");
    const bool accepted = accepted_content_type(type);
    // The body is read (or, for a type refused, skipped) whatever its type, so that the
    // connection stays in step for the next request.
    const bool complete =
        req.is_multipart_form_data()
            ? read([](const httplib::MultipartFormData&) { return true; },
                   [](const char*, std::size_t) { return true; })
            : read(accepted ? std::function<bool(const char*, std::size_t)>(append)
                            : [](const char*, std::size_t) { return true; });
    // 413 beyond --max-body-bytes: its message comes from the server's error handler.
    if (!complete && res.status == 413) return;
    if (!accepted) {
      send_error(res, 415,
                 "Content-Type " + type +
                     " is not accepted: send the JSON document as application/json",
                 "Content-Type");
      return;
    }
    if (!complete) {
      send_error(res, 400, "the request body could not be read (cut short, or bad chunked encoding)");
      return;
    }
    // httplib hands a content-reader handler the Request it owns (not a const object); the
    // body goes where the other handlers read it.
    const_cast<httplib::Request&>(req).body = std::move(body);
    handler(req, res);
  };
}

}  // namespace

//! The request body as a JSON object; an empty body is the empty object (all defaults).
json parse_body(const httplib::Request& req) {
  if (req.body.find_first_not_of(" \t\r\n") == std::string::npos) return json::object();
  return io::parse_document(req.body);
}

double realtime_factor_from(const json& doc, const Config& config) {
  double factor = 0;
  if (auto it = doc.find("realtime_factor"); it != doc.end()) {
    if (!it->is_number()) {
      throw ConfigError("realtime_factor",
                        "realtime_factor must be a number, got " + it->dump());
    }
    factor = it->get<double>();
  }
  validate_realtime_factor(factor, config);
  return factor;
}

void ApiRoutes::add(httplib::Server& http, const std::string& method, const std::string& pattern,
                    Handler handler) {
  if (method == "GET") {
    http.Get(pattern, std::move(handler));
  } else if (method == "POST") {
    http.Post(pattern, with_body(std::move(handler)));
  } else if (method == "DELETE") {
    http.Delete(pattern, std::move(handler));
  } else {
    throw std::logic_error("ApiRoutes::add: no registration for method " + method);
  }
  auto path = std::find_if(paths_.begin(), paths_.end(), [&](const Path& p) { return p.source == pattern; });
  if (path == paths_.end()) {
    // The display name: each capture group is the run id, escaped dots are dots.
    std::string name = std::regex_replace(pattern, std::regex(R"(\(\[\^/\]\+\))"), "{id}");
    name = std::regex_replace(name, std::regex(R"(\\\.)"), ".");
    path = paths_.insert(paths_.end(), {pattern, name, std::regex(pattern), {}, {}});
  }
  spdlog::debug("route {} {}", method, path->name);
  path->methods.push_back(method);
  // Allow lists the methods in one fixed order, whatever order the routes were added in.
  static const std::vector<std::string> kOrder = {"GET", "POST", "DELETE"};
  path->allow.clear();
  for (const std::string& known : kOrder) {
    if (std::find(path->methods.begin(), path->methods.end(), known) == path->methods.end()) continue;
    path->allow += (path->allow.empty() ? "" : ", ") + known;
  }
}

bool ApiRoutes::answer_disallowed_method(const httplib::Request& req, httplib::Response& res) const {
  for (const Path& path : paths_) {
    if (!std::regex_match(req.path, path.pattern)) continue;
    if (std::find(path.methods.begin(), path.methods.end(), req.method) != path.methods.end()) return false;
    res.set_header("Allow", path.allow);
    if (req.method == "OPTIONS") {
      res.status = 204;
    } else {
      send_error(res, 405, req.method + " is not allowed on " + req.path + " (allowed: " + path.allow + ")");
    }
    return true;
  }
  return false;
}

std::string ApiRoutes::route_of(const std::string& path) const {
  for (const Path& p : paths_) {
    if (std::regex_match(path, p.pattern)) return p.name;
  }
  return {};
}

void send_error(httplib::Response& res, int status, const std::string& message,
                const std::string& field) {
  send_json(res, status,
            json{{"error", message}, {"field", field.empty() ? json(nullptr) : json(field)}});
}

void send_config_error(httplib::Response& res, const ConfigError& e) {
  const auto field_or_null = [](const std::string& f) { return f.empty() ? json(nullptr) : json(f); };
  json errors = json::array();
  for (const FieldError& f : e.errors()) errors.push_back({{"field", field_or_null(f.field)}, {"message", f.message}});
  // error/field repeat the first entry for clients that read one.
  send_json(res, 400, json{{"error", e.what()}, {"field", field_or_null(e.field())}, {"errors", std::move(errors)}});
}

std::shared_ptr<const ApiRoutes> install_routes(httplib::Server& http, RunManager& runs,
                                                const ServerConfig& config,
                                                std::atomic<int>& open_streams,
                                                const std::function<void(ApiRoutes&)>& more) {
  auto api = std::make_shared<ApiRoutes>();
  const AddRoute add{[&http, api](const char* method, const std::string& pattern,
                                   std::vector<std::string> query, Handler handler) {
    api->add(http, method, pattern, guarded(std::move(handler), std::move(query)));
  }};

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

  // The reference of a configuration (usually just its trajectory) and its warnings, no run.
  add("POST", "/api/paths/preview", [](const httplib::Request& req, httplib::Response& res) {
    send_json(res, 200, io::path_preview_to_json(io::config_from_json(parse_body(req))));
  });

  add("POST", "/api/simulate", [&runs](const httplib::Request& req, httplib::Response& res) {
    const io::SimulateRequest request = io::simulate_request_from_json(parse_body(req));
    const auto result = io::run(request);
    if (result.samples.size() > 1) runs.add_substeps((result.samples.size() - 1) *
                                                 static_cast<std::uint64_t>(request.config.substeps));
    send_json(res, 200, io::result_to_json(request, result));
  });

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
    const std::optional<std::uint64_t> group = group_filter(req);
    const std::optional<std::string> label =
        req.has_param("label") ? std::optional(req.get_param_value("label")) : std::nullopt;
    const bool filtered = group || label;
    const std::uint64_t limit = query_integer(req, "limit", kDefaultPageSize, 1, kMaxPageSize);
    std::uint64_t before = query_integer(req, "before", 0, 1, UINT64_MAX);
    // One more than asked tells whether there is a next page. A filter reads on through the
    // pages until it has that many of the runs it selects (or there are no more).
    json list = json::array();
    for (;;) {
      const auto page = runs.page(before, static_cast<std::size_t>(limit) + 1);
      std::string last_id;
      for (const auto& entry : page) {
        json summary = entry.live ? run_summary(*entry.live) : json::parse(entry.summary);
        last_id = summary["id"].get<std::string>();
        if (group && summary.value("group", json(nullptr)) != json(*group)) continue;
        if (label && summary.value("label", json(nullptr)) != json(*label)) continue;
        list.push_back(std::move(summary));
      }
      if (!filtered || list.size() > limit || page.size() <= limit) break;
      before = std::stoull(last_id);
    }
    const bool has_more = list.size() > limit;
    if (has_more) list.erase(list.begin() + static_cast<std::ptrdiff_t>(limit), list.end());
    json next = nullptr;
    if (has_more && !list.empty()) next = list.back()["id"];
    send_json(res, 200, {{"runs", std::move(list)}, {"next_before", std::move(next)}});
  });

  // ?wait=S: a long poll that answers once the run has reached a final status, or after S
  // seconds, whichever comes first (the document says which by its status).
  add("GET", R"(/api/runs/([^/]+))", {"wait"},
      [&runs, &config, &open_streams](const httplib::Request& req, httplib::Response& res) {
        const std::uint64_t wait = query_integer(req, "wait", 0, 0, kMaxWaitSeconds);
        auto run = find_run(runs, req, res);
        if (!run) return;
        if (wait > 0 && !is_final(run->snapshot().status)) {
          if (!take_stream_slot(res, config, open_streams)) return;
          struct Slot {
            std::atomic<int>& open;
            ~Slot() { --open; }
          } slot{open_streams};
          // The log closes with the final status (and at shutdown, which cancels every run).
          run->events().wait_closed(std::chrono::steady_clock::now() + std::chrono::seconds(wait));
        }
        send_json(res, 200, run_detail(*run));
      });

  add("DELETE", R"(/api/runs/([^/]+))",
      [&runs](const httplib::Request& req, httplib::Response& res) {
        auto run = find_run(runs, req, res);
        if (!run) return;
        if (!runs.cancel(run)) {
          send_status_conflict(res, "run", run->id(), run->snapshot().status,
                               "only a queued or running run can be cancelled");
          return;
        }
        send_json(res, 200, run_detail(*run));
      });

  add("GET", R"(/api/runs/([^/]+)/result)",
      [&runs](const httplib::Request& req, httplib::Response& res) {
        auto run = find_run(runs, req, res);
        if (!run) return;
        if (auto result = finished_result(*run, res, false)) {
          res.set_content(*result, "application/json");
        }
      });

  add("GET", R"(/api/runs/([^/]+)/result\.csv)",
      [&runs](const httplib::Request& req, httplib::Response& res) {
        auto run = find_run(runs, req, res);
        if (!run) return;
        if (auto csv = finished_result(*run, res, true)) {
          res.set_header("Content-Disposition",
                         "attachment; filename=\"cdnc-run-" + run->id() + ".csv\"");
          res.set_content(*csv, "text/csv");
        }
      });

  add("GET", R"(/api/runs/([^/]+)/events)", {"last_event_id", "only"},
      [&runs, &config, &open_streams](const httplib::Request& req, httplib::Response& res) {
        stream_events(req, res, runs, config, open_streams);
      });

  install_controller_routes(add, runs);
  install_study_routes(add, runs, config, open_streams);
  if (more) more(*api);

  // Anything under /api no route took: 405 (with Allow) for a known path, else 404.
  const auto unmatched = [api](const httplib::Request& req, httplib::Response& res) {
    if (!api->answer_disallowed_method(req, res)) send_error(res, 404, "no API endpoint " + req.path);
  };
  const std::string any_api = R"(/api(/.*)?)";
  http.Get(any_api, unmatched);
  http.Post(any_api, unmatched);
  http.Put(any_api, unmatched);
  http.Patch(any_api, unmatched);
  http.Delete(any_api, unmatched);
  http.Options(any_api, unmatched);
  return api;
}

}  // namespace cdnc::server
