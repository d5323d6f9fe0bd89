// cdnc-server's assembly (http_server.hpp): the one file that includes every room. It opens the
// store, starts the job managers, installs the API and the static files, and puts access control,
// the security headers, the request log and the metrics around every request.
#include "cdnc/server/http_server.hpp"

// cdnc headers before <httplib.h> (see NOTES.md: <resolv.h> macros).
#include "cdnc/io/json.hpp"
#include "api/api.hpp"
#include "api/metrics.hpp"
#include "api/views.hpp"
#include "http/access.hpp"
#include "http/connection_server.hpp"
#include "http/routing.hpp"
#include "http/tls_transport.hpp"
#include "jobs/run_manager.hpp"
#include "store/job_store.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <string_view>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <thread>

#ifndef CDNC_VERSION
#define CDNC_VERSION "0.0.0"
#endif

namespace cdnc::server {

namespace {

ConnectionLimits limits_from(const ServerConfig& config);
bool is_api(const std::string& path);
httplib::Headers security_headers(bool tls);

using SteadyClock = std::chrono::steady_clock;

//! stop() lets the open event streams send their last events for at most this long, looking
//! every kDrainPoll whether they are done.
constexpr std::chrono::milliseconds kStreamDrain{300};
constexpr std::chrono::milliseconds kDrainPoll{5};

//! When the request being served on this thread arrived (httplib serves a request, its
//! handlers and its logger on one thread).
thread_local std::optional<SteadyClock::time_point> request_start;
//! The role the request being served on this thread was let in with, for the audit line.
thread_local Role request_role = Role::none;

//! The headers every response carries. The dashboard and /api/docs load their scripts and styles
//! from files only, so the policy needs no 'unsafe-inline'; figures export through data: URLs.
httplib::Headers security_headers(bool tls) {
  httplib::Headers headers{
      {"Content-Security-Policy",
       "default-src 'self'; img-src 'self' data: blob:; object-src 'none'; base-uri 'none'; "
       "form-action 'self'; frame-ancestors 'none'"},
      {"X-Content-Type-Options", "nosniff"},
      {"Referrer-Policy", "no-referrer"},
      {"X-Frame-Options", "DENY"},
  };
  if (tls) headers.emplace("Strict-Transport-Security", "max-age=31536000");
  return headers;
}

//! A path or field as the log writes it: control bytes and backslashes as \xNN, so that no
//! request can start a line of its own (a forged `audit:` line) or hide one.
std::string loggable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f || c == '\\') {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xf];
    } else {
      out += ch;
    }
  }
  return out;
}

//! httplib reads a body for these methods only (a DELETE only with a Content-Length): any
//! other request that carries one would leave it on the connection as the next request.
bool library_reads_body(const httplib::Request& req) {
  return req.method == "POST" || req.method == "PUT" || req.method == "PATCH" ||
         (req.method == "DELETE" && req.has_header("Content-Length"));
}

//! The request announces a body (a non-zero Content-Length, or a Transfer-Encoding).
bool carries_body(const httplib::Request& req) {
  if (req.has_header("Transfer-Encoding")) return true;
  const std::string length = req.get_header_value("Content-Length");
  return !length.empty() && length.find_first_not_of('0') != std::string::npos;
}

bool equals_ignoring_case(const std::string& a, const std::string& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

//! Why the request's framing is refused (a 400, and the connection closed), or empty: the
//! ambiguities a proxy in front may resolve otherwise than httplib does (it takes the first of
//! two lengths, a chunked body over a length, and reads `abc` as 0).
std::string framing_problem(const httplib::Request& req) {
  const auto lengths = req.get_header_value_count("Content-Length");
  const auto encodings = req.get_header_value_count("Transfer-Encoding");
  if (lengths > 1) return "more than one Content-Length header";
  if (encodings > 1) return "more than one Transfer-Encoding header";
  if (lengths == 1 && encodings == 1) return "both Content-Length and Transfer-Encoding";
  if (lengths == 1) {
    const std::string value = req.get_header_value("Content-Length");
    if (value.empty() || value.size() > 18 || value.find_first_not_of("0123456789") != std::string::npos) {
      return "Content-Length is not a number of bytes";
    }
  }
  if (encodings == 1 && !equals_ignoring_case(req.get_header_value("Transfer-Encoding"), "chunked")) {
    return "Transfer-Encoding other than chunked";
  }
  if (carries_body(req) && !library_reads_body(req)) return "a " + req.method + " request with a body";
  if (req.path.find_first_of(std::string("\0\x01\x02\x03\x04\x05\x06\x07\x08\t\n\x0b\x0c\r\x0e\x0f"
                                         "\x10\x11\x12\x13\x14\x15\x16\x17\x18\x19\x1a\x1b\x1c\x1d\x1e\x1f\x7f", 33)) !=
      std::string::npos) {
    return "a control character (such as %00 or %0A) in the path";
  }
  return {};
}

//! The static mount points (prefix, canonical directory), longest prefix first, as
//! install_static_files() lays them out: the web root at /, docs/ and examples/ beside it.
std::vector<std::pair<std::string, std::filesystem::path>> static_mounts(const std::string& web_root) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path root = fs::canonical(web_root, ec);
  if (ec) return {};
  std::vector<std::pair<std::string, fs::path>> mounts;
  for (const char* name : {"docs", "examples"}) {
    const fs::path dir = fs::canonical(root.parent_path() / name, ec);
    if (!ec) mounts.emplace_back(std::string("/") + name + "/", dir);
  }
  mounts.emplace_back("/", root);
  return mounts;
}

//! A static path whose file is a symbolic link (or lies under one) that leads out of its mount.
bool leaves_mount(const std::vector<std::pair<std::string, std::filesystem::path>>& mounts, const std::string& path) {
  namespace fs = std::filesystem;
  for (const auto& [prefix, dir] : mounts) {
    if (path.rfind(prefix, 0) != 0) continue;
    std::error_code ec;
    const fs::path real = fs::canonical(dir / path.substr(prefix.size()), ec);
    if (ec) return false;  // no such file: the file handler's 404
    const auto [end, ignored] = std::mismatch(dir.begin(), dir.end(), real.begin(), real.end());
    return end != dir.end();
  }
  return false;
}

//! Plain error answer of the pre-routing checks: JSON under /api, text elsewhere.
void answer_error(const httplib::Request& req, httplib::Response& res, int status, const std::string& message) {
  if (is_api(req.path) || req.path == "/metrics") {
    send_error(res, status, message);
  } else {
    res.status = status;
    res.set_content(message + "\n", "text/plain");
  }
}

//! The value of form field `name` in an application/x-www-form-urlencoded body, decoded.
std::string form_field(const std::string& body, const std::string& name) {
  httplib::Params params;
  httplib::detail::parse_query_text(body, params);
  const auto found = params.find(name);
  return found == params.end() ? std::string() : found->second;
}

AccessRequest access_request(const httplib::Request& req) {
  AccessRequest request;
  request.method = req.method;
  request.path = req.path;
  request.remote_addr = req.remote_addr;
  request.authorization = req.get_header_value("Authorization");
  request.cookie = req.get_header_value("Cookie");
  request.origin = req.get_header_value("Origin");
  request.referer = req.get_header_value("Referer");
  request.host = req.get_header_value("Host");
  if (req.method == "GET" && (req.path == "/" || req.path == "/index.html") && req.has_param("token")) {
    request.has_query_token = true;
    request.query_token = req.get_param_value("token");
  }
  request.preflight = req.method == "OPTIONS" && req.has_header("Access-Control-Request-Method");
  return request;
}

//! The answer of a request that access control stops: JSON under /api, a short page elsewhere.
void answer_refused(const httplib::Request& req, httplib::Response& res, const AccessDecision& decision) {
  for (const auto& [name, value] : decision.headers) res.set_header(name, value);
  res.status = decision.status;
  if (decision.status == 204 || decision.status == 303) return;
  if (is_api(req.path) || req.path == "/metrics") {
    send_error(res, decision.status, decision.message);
  } else {
    res.set_content("<!doctype html><meta charset=\"utf-8\"><title>cdnc: sign in</title>"
                    "<p>" + decision.message + ". <a href=\"/\">Sign in again</a>.</p>\n",
                    "text/html");
  }
}

//! HTTPS through cpp-httplib's OpenSSL server (tls_transport.hpp), or the connection front of
//! connection_server.hpp.
std::unique_ptr<httplib::Server> make_transport(const ServerConfig& config) {
  if (config.tls_cert.empty()) return std::make_unique<ConnectionServer>(limits_from(config));
  return make_tls_transport(config);
}

ConnectionLimits limits_from(const ServerConfig& config) {
  ConnectionLimits limits;
  limits.read_timeout = config.read_timeout;
  limits.write_timeout = config.write_timeout;
  limits.keep_alive_timeout = config.keep_alive_timeout;
  limits.body_timeout = config.body_timeout;
  for (const auto& [name, value] : security_headers(!config.tls_cert.empty())) {
    limits.extra_headers += name + ": " + value + "\r\n";
  }
  // Event streams and long polls leave their worker once their head is out (the StreamLoop
  // holds them): the workers are for requests alone.
  limits.max_threads = static_cast<std::size_t>(config.http_threads);
  return limits;
}

bool is_api(const std::string& path) { return path == "/api" || path.rfind("/api/", 0) == 0; }

std::unique_ptr<JobStore> open_store(const ServerConfig& config) {
  if (config.data_dir.empty()) return make_memory_store();
  return open_sqlite_store(config.data_dir);
}


//! The documents the store keeps are the ones the API serves, written the same way.
RunViews api_views() {
  return {[](const Run& run) { return served_text(run_summary(run)); },
          [](const Run& run) { return served_text(run_detail(run)); }};
}

}  // namespace

std::string default_web_root() {
  // Installed: <prefix>/bin/cdnc-server and <prefix>/share/cdnc/web. The build tree mirrors it
  // (build/share/cdnc/web links to the source's web/), so no path is baked in at build time.
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "share/cdnc/web";
  return (exe.parent_path().parent_path() / "share" / "cdnc" / "web").lexically_normal().string();
}

const char* version() { return CDNC_VERSION; }

HttpServer::HttpServer(const ServerConfig& config)
    : config_(resolved(config)),
      store_(open_store(config_)),
      runs_(std::make_unique<RunManager>(config_, *store_, api_views())),
      metrics_(std::make_shared<MetricsRegistry>()),
      http_(make_transport(config_)) {
  if (config_.web_root.empty()) config_.web_root = default_web_root();
  config_.access = resolve_access(config_, &token_generated_);
  config_.access.allowed_hosts.push_back(config_.host);  // the bound address answers to itself
  if (config_.access.no_auth) {
    spdlog::warn("--no-auth: anyone who reaches {}:{} may start, read and delete runs", config_.host,
                 config_.port);
  }
  access_ = std::make_shared<AccessControl>(config_.access, !config_.tls_cert.empty());
  auto& http = *http_;
  http.set_default_headers(security_headers(!config_.tls_cert.empty()));

  // Connections, threads and timeouts: connection_server.hpp.
  http.set_tcp_nodelay(true);
  http.set_payload_max_length(config_.max_body_bytes);

  // Filled in below, once the routes are registered; the logger runs only after listen().
  auto api_table = std::make_shared<std::shared_ptr<const ApiRoutes>>();
  http.set_logger([metrics = metrics_, api_table](const httplib::Request& req,
                                                  const httplib::Response& res) {
    // httplib logs a response once it is written: a connection that must not serve another
    // request ends here over TLS (the plain transport ends it in connection_server.cpp).
    if (close_after_response_requested()) end_tls_connection_after_response();
    double ms = 0;
    if (request_start) {
      ms = std::chrono::duration<double, std::milli>(SteadyClock::now() - *request_start).count();
      request_start.reset();
    }
    const std::string path = loggable(req.path);
    spdlog::info("{} {} {} {:.1f} ms", loggable(req.method), path, res.status, ms);
    // The audit trail of every change: who (address and role), what and how it ended. It never
    // holds a credential: the path has no query, and no header is logged.
    if (req.method == "POST" || req.method == "DELETE") {
      spdlog::info("audit: {} role={} {} {} -> {}", loggable(req.remote_addr), role_name(request_role),
                   loggable(req.method), path, res.status);
    }
    request_role = Role::none;
    // Metrics by route pattern; a path no route matches is "unmatched" (API) or "static".
    // Only API paths and /metrics are routes; the patterns are not tried on static files.
    const bool api_path = is_api(req.path);
    std::string route = (api_path || req.path == "/metrics") && *api_table
                            ? (*api_table)->route_of(req.path)
                            : std::string();
    if (route.empty()) route = api_path ? "unmatched" : "static";
    metrics->observe(req.method, route, res.status, ms / 1000.0);
  });

  // Statuses the routes did not fill in (the library's own 404, 413, 400 …) get a JSON body
  // under /api and a short text elsewhere.
  const std::string too_large = "request body too large (the limit is " +
                                std::to_string(config_.max_body_bytes) + " bytes)";
  http.set_error_handler(httplib::Server::HandlerWithResponse(
      [too_large](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    std::string message;
    switch (res.status) {
      case 404: message = "not found: " + req.path; break;
      case 413: message = too_large; break;
      case 400: message = "bad request"; break;
      default: message = "HTTP status " + std::to_string(res.status); break;
    }
    if (is_api(req.path) || res.status == 413) {
      send_error(res, res.status, message);
    } else {
      res.set_content(message + "\n", "text/plain");
    }
    return httplib::Server::HandlerResponse::Handled;
  }));
  http.set_exception_handler(
      [](const httplib::Request& req, httplib::Response& res, std::exception_ptr error) {
        std::string what = "unknown exception";
        try {
          std::rethrow_exception(error);
        } catch (const std::exception& e) {
          what = e.what();
        } catch (...) {
        }
        spdlog::error("{} {}: unexpected exception: {}", loggable(req.method), loggable(req.path), loggable(what));
        send_error(res, 500, kInternalErrorMessage);
      });

  // The session: its role for the page (decided before routing), and sign-out.
  const auto session_routes = [access = access_](const AddRoute& add) {
    add("GET", "/api/session", [access](const httplib::Request&, httplib::Response& res) {
      send_json(res, 200, {{"role", role_name(request_role)}, {"auth", access->enabled()}});
    });
    add("DELETE", "/api/session", [access](const httplib::Request& req, httplib::Response& res) {
      res.set_header("Set-Cookie", access->sign_out(req.get_header_value("Cookie")));
      res.status = 204;
    });
  };
  const auto api =
      install_api(http, ApiContext{*runs_, *store_, config_, open_streams_, *metrics_}, session_routes);
  *api_table = api;
  http.set_pre_routing_handler([api, access = access_, max_body = config_.max_body_bytes,
                                 mounts = static_mounts(config_.web_root)](
                                   const httplib::Request& req, httplib::Response& res) {
    request_start = SteadyClock::now();
    reset_close_after_response();
    // Every answer given here, before any body is read, closes a connection that announced
    // one: the unread body must never be parsed as the next request.
    const auto refuse = [&](int status, const std::string& message) {
      answer_error(req, res, status, message);
      if (carries_body(req)) close_after_response();
      return httplib::Server::HandlerResponse::Handled;
    };
    if (const std::string problem = framing_problem(req); !problem.empty()) {
      close_after_response();
      answer_error(req, res, 400, "bad request: " + problem);
      return httplib::Server::HandlerResponse::Handled;
    }
    const AccessDecision decision = access->decide(access_request(req));
    request_role = decision.role;
    if (!decision.allowed) {
      answer_refused(req, res, decision);
      if (carries_body(req)) close_after_response();
      return httplib::Server::HandlerResponse::Handled;
    }
    for (const auto& [name, value] : decision.headers) res.set_header(name, value);
    // httplib's file handler follows symbolic links: one that leads out of the web root is
    // answered as a file that is not there.
    if ((req.method == "GET" || req.method == "HEAD") && !is_api(req.path) && leaves_mount(mounts, req.path)) {
      answer_error(req, res, 404, "not found: " + req.path);
      return httplib::Server::HandlerResponse::Handled;
    }

    // A request with a body that no route takes is answered now, not after its body: else a
    // client without a token could hold a worker for the whole body deadline.
    const bool expects_body = req.method == "POST" || req.method == "PUT" || req.method == "PATCH";
    const bool routed = api->takes(req.method, req.path) || (req.method == "POST" && req.path == "/sign-in");
    if ((expects_body || carries_body(req)) && !routed) {
      if (api->answer_disallowed_method(req, res)) {
        if (carries_body(req)) close_after_response();
        return httplib::Server::HandlerResponse::Handled;
      }
      if (!is_api(req.path)) res.set_header("Allow", "GET, HEAD");
      return refuse(is_api(req.path) ? 404 : 405,
                    is_api(req.path) ? "no API endpoint " + req.path
                                     : req.method + " is not allowed on " + req.path + " (static files: GET, HEAD)");
    }
    // For a POST without Content-Length (curl -X POST sends none) httplib waits for a body
    // until its read timeout, then answers 400 before any route sees it: 411 at once.
    const bool bodiless = !req.has_header("Content-Length") && !req.has_header("Transfer-Encoding");
    if (bodiless && expects_body) {
      send_error(res, 411, "a " + req.method + " needs a Content-Length header (send {} for the defaults)");
      return httplib::Server::HandlerResponse::Handled;
    }
    // A body over the limit is refused on its Content-Length, not after it has been read.
    if (const std::string length = req.get_header_value("Content-Length");
        !length.empty() && std::stoull(length) > max_body) {
      return refuse(413, "request body too large (the limit is " + std::to_string(max_body) + " bytes)");
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  http.set_post_routing_handler([](const httplib::Request& req, httplib::Response& res) {
    // An error answer to a request whose body a route may have left unread (a 415, a 400 of
    // a chunked body cut short): close rather than guess where the next request starts.
    if (res.status >= 400 && carries_body(req)) close_after_response();
    if (close_after_response_requested()) {
      res.headers.erase("Keep-Alive");
      res.headers.erase("Connection");
      res.set_header("Connection", "close");
    }
    // API answers are live data (and may name a session's role): never cached.
    if ((is_api(req.path) || req.path == "/metrics") && !res.has_header("Cache-Control")) {
      res.set_header("Cache-Control", "no-store");
    }
  });

  // Sign-in by POST (the dashboard's form): the token goes in the body, never in a URL that a
  // proxy's access log keeps. `next` is where to go back to (a shared #runs=… link).
  spdlog::debug("route POST /sign-in");
  http.Post("/sign-in", [access = access_](const httplib::Request& req, httplib::Response& res) {
    const AccessDecision decision =
        access->sign_in(form_field(req.body, "token"), req.remote_addr, form_field(req.body, "next"));
    request_role = decision.role;
    for (const auto& [name, value] : decision.headers) res.set_header(name, value);
    res.status = decision.status;
    if (decision.status != 303) {
      res.set_content("<!doctype html><meta charset=\"utf-8\"><title>cdnc: sign in</title>"
                      "<p>" + decision.message + ". <a href=\"/\">Sign in again</a>.</p>\n",
                      "text/html");
    }
  });

  install_static_files(http, config_.web_root);
}

HttpServer::~HttpServer() {
  stop();
  runs_->stop();
}

int HttpServer::bind() {
  int port = config_.port;
  if (port == 0) {
    port = http_->bind_to_any_port(config_.host);
    if (port < 0) port = 0;
  } else if (!http_->bind_to_port(config_.host, port)) {
    port = 0;
  }
  if (port <= 0) {
    throw std::runtime_error("cannot listen on " + config_.host + ":" +
                             std::to_string(config_.port));
  }
  if (auto* front = dynamic_cast<ConnectionServer*>(http_.get())) front->after_bind();
  config_.port = port;
  return port;
}

bool HttpServer::listen() {
  const bool ok = http_->listen_after_bind();
  if (auto* front = dynamic_cast<ConnectionServer*>(http_.get())) front->shutdown_connections();
  return ok;
}

void HttpServer::stop() {
  // Cancelling closes every run's log, so each stream writes its last events and ends by
  // itself (and each long poll answers); the stream loop would otherwise cut them when the
  // connections shut down (on TLS, httplib's stop() at their next poll).
  runs_->begin_stop();
  const auto deadline = SteadyClock::now() + kStreamDrain;
  while (open_streams_.load() > 0 && SteadyClock::now() < deadline) {
    std::this_thread::sleep_for(kDrainPoll);
  }
  http_->stop();
}

std::string HttpServer::store_location() const { return runs_->store_location(); }

void HttpServer::join_runs() { runs_->stop(); }

bool HttpServer::is_running() const { return http_->is_running(); }

std::optional<std::string> HttpServer::sign_in_url() const {
  if (!token_generated_) return std::nullopt;
  const std::string scheme = config_.tls_cert.empty() ? "http" : "https";
  return scheme + "://" + config_.host + ":" + std::to_string(config_.port) + "/?token=" + config_.access.token;
}

}  // namespace cdnc::server
