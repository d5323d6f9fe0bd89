#pragma once
// What every route answers with (private to cdnc_server):
//
//  - ApiRoutes is the one registry of the API's paths: a 405 and its Allow header, the route
//    names of /metrics and the catch-all 404 all read it, so they agree with the routes.
//  - Every JSON answer is written by served_text(), the bytes the store keeps too: a document
//    read back after a restart is the one first served.
//  - Errors are {"error", "field"} documents, built here only: 400 naming the field, 404 for an
//    id that names nothing, 409 for a job in the wrong status.
//  - Query parameters are strict: an unknown one is a 400 naming it, an integer is digits only.

#include <cstdint>
#include <functional>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/io/json.hpp"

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

  //! Whether a route takes `method` on `path` (the catch-all 404/405 of install_unmatched
  //! aside).
  bool takes(const std::string& method, const std::string& path) const;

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

//! Anything under /api that no route took: 405 (with Allow) for a known path, else 404.
//! Registered last.
void install_unmatched(httplib::Server& http, std::shared_ptr<const ApiRoutes> api);

//! What a 503 asks the client to wait (a full queue, a stopping server, too many streams) [s].
inline constexpr int kRetryAfterSeconds = 5;

//! The whole message of a 500: what went wrong goes to the log, not to the client.
inline constexpr const char* kInternalErrorMessage = "internal error (the server log has the details)";

//! A document as the API serves it. Bytes that are not UTF-8 (strings echo the request) are
//! replaced by U+FFFD, so the text is always valid JSON.
std::string served_text(const nlohmann::json& doc);

void send_json(httplib::Response& res, int status, const nlohmann::json& body);

//! A document already written (a stored one, or served_text's), as it is.
void send_text(httplib::Response& res, int status, std::string text,
               const char* type = "application/json");

//! {"error": message, "field": field or null} with this status.
void send_error(httplib::Response& res, int status, const std::string& message,
                const std::string& field = {});

//! A 400 naming every invalid field: {"error", "field"} of the first (for clients that read one)
//! and "errors": [{"field", "message"}] with all of them.
void send_config_error(httplib::Response& res, const ConfigError& e);

//! The wording runs and studies share; `what` is "run" or "study".
//! A 400/404 message for an id that names nothing.
std::string not_found_message(const std::string& what, const std::string& id);
//! 404 for an unknown (or dropped) run or study.
void send_not_found(httplib::Response& res, const std::string& what, const std::string& id);
//! The path's id: the first group its route pattern matched.
std::string path_id(const httplib::Request& req);
//! The job the path's id names in `jobs` (the run or the study manager), or
//! null with the 404 already written; `what` is "run" or "study".
template <class Jobs>
auto find_or_not_found(const Jobs& jobs, const std::string& what, const httplib::Request& req,
                       httplib::Response& res) {
  const std::string id = path_id(req);
  auto job = jobs.find(id);
  if (!job) send_not_found(res, what, id);
  return job;
}
//! 409 {"error": "<what> <id> is <status>: <rule>", "field": null, "status": <status>}.
void send_status_conflict(httplib::Response& res, const std::string& what, const std::string& id,
                          const std::string& status, const std::string& rule);

//! A query parameter that must be an integer in [min, max]; `fallback` when absent.
//! ConfigError naming the parameter otherwise.
std::uint64_t query_integer(const httplib::Request& req, const std::string& name,
                            std::uint64_t fallback, std::uint64_t min, std::uint64_t max);

//! A 400 naming the first query parameter the route does not take, as an unknown body field is.
void refuse_unknown_parameters(const httplib::Request& req, const std::vector<std::string>& known);

//! The request body as a JSON object; an empty body is the empty object (all defaults).
nlohmann::json parse_body(const httplib::Request& req);

}  // namespace cdnc::server
