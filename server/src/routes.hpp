#pragma once
// The REST API and the event streams (private to cdnc_server).

#include <atomic>
#include <functional>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include "cdnc/io/json.hpp"

#include "cdnc/server/run_manager.hpp"
#include "cdnc/server/server_config.hpp"

namespace httplib {
class Server;
struct Request;
struct Response;
}

namespace cdnc::server {

//! The API's paths and the methods each takes, filled in as the handlers are registered, so
//! that a 405 and its Allow header always agree with the routes themselves.
class ApiRoutes {
 public:
  using Handler = std::function<void(const httplib::Request&, httplib::Response&)>;

  //! Registers `handler` for `method` (GET, POST or DELETE) on the regex `pattern`. A POST's
  //! body is read here whatever its Content-Type (JSON, or JSON text sent form-encoded by
  //! `curl -d`), up to --max-body-bytes; any other Content-Type is a 415 naming the header.
  void add(httplib::Server& http, const std::string& method, const std::string& pattern, Handler handler);

  //! 405 with Allow (204 for OPTIONS) when req's method has no route on a known path; false,
  //! leaving `res` alone, when the path is unknown or the method is allowed.
  bool answer_disallowed_method(const httplib::Request& req, httplib::Response& res) const;

  //! The route pattern a path matches, as OpenAPI writes it ("/api/runs/{id}"); empty if none.
  std::string route_of(const std::string& path) const;

 private:
  struct Path {
    std::string source;
    std::string name;  ///< "/api/runs/{id}"
    std::regex pattern;
    std::vector<std::string> methods;
    std::string allow;  ///< the Allow header: "GET, DELETE"
  };
  std::vector<Path> paths_;
};

//! Registers every /api route, then the catch-alls that answer 405 or 404 under /api.
//! `open_streams` counts the event streams being served (it must outlive them).
//! `more` registers further routes (metrics, docs) before the catch-alls.
std::shared_ptr<const ApiRoutes> install_routes(httplib::Server& http, RunManager& runs,
                                                const ServerConfig& config,
                                                std::atomic<int>& open_streams,
                                                const std::function<void(ApiRoutes&)>& more = {});

//! GET /api/runs entry and GET /api/runs/{id} of a run (as stored for a run from the store).
nlohmann::json run_summary(const Run& run);
nlohmann::json run_detail(const Run& run);

//! Registers a guarded handler (ConfigError → 400 naming the field, QueueFull → 503, …) that
//! takes the query parameters listed (any other is a 400 naming it) and no others.
struct AddRoute {
  std::function<void(const char* method, const std::string& pattern, std::vector<std::string> query,
                     ApiRoutes::Handler)>
      add;
  void operator()(const char* method, const std::string& pattern, ApiRoutes::Handler handler) const {
    add(method, pattern, {}, std::move(handler));
  }
  void operator()(const char* method, const std::string& pattern, std::vector<std::string> query,
                  ApiRoutes::Handler handler) const {
    add(method, pattern, std::move(query), std::move(handler));
  }
};

//! The wording of the errors runs and studies share; `what` is "run" or "study".
//! A 400/404 message for an id that names nothing.
std::string not_found_message(const std::string& what, const std::string& id);
//! 404 for an unknown (or dropped) run or study.
void send_not_found(httplib::Response& res, const std::string& what, const std::string& id);
//! 409 {"error": "<what> <id> is <status>: <rule>", "field": null, "status": <status>}.
void send_status_conflict(httplib::Response& res, const std::string& what, const std::string& id,
                          RunStatus status, const std::string& rule);

//! `label` of a run request: at most kMaxLabelBytes bytes of UTF-8 without control characters,
//! not empty; "" when absent. ConfigError (field `label`) otherwise.
inline constexpr std::size_t kMaxLabelBytes = 64;
std::string label_from(const nlohmann::json& doc);

//! GET /api/controllers and POST /api/compare (routes_controllers.cpp).
void install_controller_routes(const AddRoute& add, RunManager& runs);

//! /api/studies (routes_studies.cpp); the study manager lives as long as the routes.
void install_study_routes(const AddRoute& add, RunManager& runs, const ServerConfig& config,
                          std::atomic<int>& open_streams);

//! The request body as a JSON object; an empty body is the empty object (all defaults).
nlohmann::json parse_body(const httplib::Request& req);

//! `realtime_factor` of a run request (0 when absent), validated against the configuration.
double realtime_factor_from(const nlohmann::json& doc, const Config& config);

void send_json(httplib::Response& res, int status, const nlohmann::json& body);

//! Long polls and event streams each hold an HTTP thread: a long poll (GET /api/runs/{id}?wait=)
//! counts against --max-streams as a stream does. `wait` is at most this many seconds.
inline constexpr std::uint64_t kMaxWaitSeconds = 60;

//! Last-Event-ID (header, or `last_event_id` in the query for a first connection): the last
//! event the client has; 0 when neither is given. ConfigError naming the one given if bad.
std::uint64_t resume_cursor(const httplib::Request& req);

//! Takes one of the --max-streams slots that event streams and long polls share, or answers 503
//! with Retry-After; the caller decrements open_streams when it is done with the slot.
bool take_stream_slot(httplib::Response& res, const ServerConfig& config, std::atomic<int>& open_streams);

//! `?only=status` of an event stream: true for status and done events alone (a cheap way to
//! follow a run's progress and end); ConfigError naming `only` for any other value.
bool status_only(const httplib::Request& req);

//! Serves `log` from after `cursor` as text/event-stream until its last event, or answers 503 with
//! Retry-After past --max-streams. `owner` keeps the log alive while the stream lasts; `name`
//! ("run 3", "study 2") is for the log. `only_status`: status and done events alone (their ids
//! as in the whole stream, so Last-Event-ID resumes either).
void serve_event_log(httplib::Response& res, std::shared_ptr<const void> owner, const EventLog& log,
                     std::string name, std::uint64_t cursor, const ServerConfig& config,
                     std::atomic<int>& open_streams, bool only_status = false);

//! What a 503 asks the client to wait (a full queue, a stopping server, too many streams) [s].
inline constexpr int kRetryAfterSeconds = 5;

//! The whole message of a 500: what went wrong goes to the log, not to the client.
inline constexpr const char* kInternalErrorMessage = "internal error (the server log has the details)";

//! {"error": message, "field": field or null} with this status. Bytes of `message` or `field`
//! that are not UTF-8 are replaced by U+FFFD, so the document is always valid JSON.
void send_error(httplib::Response& res, int status, const std::string& message,
                const std::string& field = {});

//! A 400 naming every invalid field: {"error", "field"} of the first (for clients that read one)
//! and "errors": [{"field", "message"}] with all of them.
void send_config_error(httplib::Response& res, const ConfigError& e);

}  // namespace cdnc::server
