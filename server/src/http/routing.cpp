// The answers every route shares: the route table, JSON bodies and error documents, the strict
// query parameters and the request body of a POST (routing.hpp).
#include "http/routing.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "integers.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <regex>

namespace cdnc::server {

using io::json;

std::string served_text(const json& doc) {
  // Strings echo the request (paths, header values, keys): replace what is not UTF-8 rather
  // than throw while answering.
  return doc.dump(-1, ' ', false, json::error_handler_t::replace);
}

void send_json(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(served_text(body), "application/json");
}

void send_text(httplib::Response& res, int status, std::string text, const char* type) {
  res.status = status;
  res.set_content(std::move(text), type);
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

std::string not_found_message(const std::string& what, const std::string& id) {
  return "no " + what + " with id \"" + id + "\" (unknown, or dropped)";
}

std::string path_id(const httplib::Request& req) { return req.matches[1]; }

void send_not_found(httplib::Response& res, const std::string& what, const std::string& id) {
  send_error(res, 404, not_found_message(what, id));
}

void send_status_conflict(httplib::Response& res, const std::string& what, const std::string& id,
                          const std::string& status, const std::string& rule) {
  send_json(res, 409,
            {{"error", what + " " + id + " is " + status + ": " + rule},
             {"field", nullptr},
             {"status", status}});
}

std::uint64_t query_integer(const httplib::Request& req, const std::string& name,
                            std::uint64_t fallback, std::uint64_t min, std::uint64_t max) {
  if (!req.has_param(name)) return fallback;
  const std::string text = req.get_param_value(name);
  const std::optional<std::uint64_t> value = parse_unsigned(text);
  if (!value || *value < min || *value > max) {
    throw ConfigError(name, name + " must be an integer in [" + std::to_string(min) + ", " +
                                std::to_string(max) + "], got \"" + text + "\"");
  }
  return *value;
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

//! The request body as a JSON object; an empty body is the empty object (all defaults).
json parse_body(const httplib::Request& req) {
  if (req.body.find_first_not_of(" \t\r\n") == std::string::npos) return json::object();
  return io::parse_document(req.body);
}

namespace {

//! Whether a POST body of this Content-Type is read as JSON text: none, or JSON (application/json
//! or a +json type). Form-encoded, text/plain and multipart bodies are what a page on another
//! site can send without a preflight (a no-cors fetch, a form): never read as JSON (a 415).
bool accepted_content_type(const std::string& header) {
  std::string type = header.substr(0, header.find(';'));
  type.erase(0, type.find_first_not_of(" \t"));
  type.erase(type.find_last_not_of(" \t") + 1);
  std::transform(type.begin(), type.end(), type.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const std::string suffix = "+json";
  return type.empty() || type == "application/json" ||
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
                     " is not accepted: send the JSON document as application/json (curl: -H "
                     "'Content-Type: application/json')",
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

bool ApiRoutes::takes(const std::string& method, const std::string& path) const {
  for (const Path& p : paths_) {
    if (!std::regex_match(path, p.pattern)) continue;
    if (std::find(p.methods.begin(), p.methods.end(), method) != p.methods.end()) return true;
  }
  return false;
}

std::string ApiRoutes::route_of(const std::string& path) const {
  for (const Path& p : paths_) {
    if (std::regex_match(path, p.pattern)) return p.name;
  }
  return {};
}

void install_unmatched(httplib::Server& http, std::shared_ptr<const ApiRoutes> api) {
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
}

}  // namespace cdnc::server
