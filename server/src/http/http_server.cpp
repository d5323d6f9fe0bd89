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
#include "jobs/run_manager.hpp"
#include "store/job_store.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>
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

using SteadyClock = std::chrono::steady_clock;

//! stop() lets the open event streams send their last events for at most this long, looking
//! every kDrainPoll whether they are done.
constexpr std::chrono::milliseconds kStreamDrain{300};
constexpr std::chrono::milliseconds kDrainPoll{5};
//! Under TLS (httplib's own pool, a thread a connection) at most this many threads beyond
//! --http-threads go to event streams, whatever --max-streams says.
constexpr int kMaxTlsStreamThreads = 256;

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

//! HTTPS through cpp-httplib's OpenSSL server, or the connection front of connection_server.hpp.
std::unique_ptr<httplib::Server> make_transport(const ServerConfig& config) {
  if (config.tls_cert.empty()) return std::make_unique<ConnectionServer>(limits_from(config));
  auto https = std::make_unique<httplib::SSLServer>(config.tls_cert.c_str(), config.tls_key.c_str());
  if (!https->is_valid()) {
    throw std::invalid_argument("cannot serve HTTPS with --tls-cert " + config.tls_cert + " and --tls-key " +
                             config.tls_key + ": not a readable PEM certificate and matching key");
  }
  // The library's own pool: a thread a connection, an event stream included.
  const auto threads = static_cast<std::size_t>(config.http_threads) +
                       static_cast<std::size_t>(std::min(config.max_streams, kMaxTlsStreamThreads));
  https->new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  https->set_read_timeout(std::chrono::duration_cast<std::chrono::seconds>(config.read_timeout).count(), 0);
  https->set_write_timeout(std::chrono::duration_cast<std::chrono::seconds>(config.write_timeout).count(), 0);
  https->set_keep_alive_timeout(std::chrono::duration_cast<std::chrono::seconds>(config.keep_alive_timeout).count());
  return https;
}

ConnectionLimits limits_from(const ServerConfig& config) {
  ConnectionLimits limits;
  limits.read_timeout = config.read_timeout;
  limits.write_timeout = config.write_timeout;
  limits.keep_alive_timeout = config.keep_alive_timeout;
  // Streams are capped at max_streams by their route, so http_threads always remain for the
  // short requests.
  limits.max_threads = static_cast<std::size_t>(config.max_streams) +
                       static_cast<std::size_t>(config.http_threads);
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
    double ms = 0;
    if (request_start) {
      ms = std::chrono::duration<double, std::milli>(SteadyClock::now() - *request_start).count();
      request_start.reset();
    }
    spdlog::info("{} {} {} {:.1f} ms", req.method, req.path, res.status, ms);
    // The audit trail of every change: who (address and role), what and how it ended. It never
    // holds a credential: the path has no query, and no header is logged.
    if (req.method == "POST" || req.method == "DELETE") {
      spdlog::info("audit: {} role={} {} {} -> {}", req.remote_addr, role_name(request_role), req.method,
                   req.path, res.status);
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
        spdlog::error("{} {}: unexpected exception: {}", req.method, req.path, what);
        send_error(res, 500, kInternalErrorMessage);
      });

  const auto api = install_api(http, ApiContext{*runs_, *store_, config_, open_streams_, *metrics_});
  *api_table = api;
  http.set_pre_routing_handler([api, access = access_](const httplib::Request& req, httplib::Response& res) {
    request_start = SteadyClock::now();
    const AccessDecision decision = access->decide(access_request(req));
    request_role = decision.role;
    if (!decision.allowed) {
      answer_refused(req, res, decision);
      return httplib::Server::HandlerResponse::Handled;
    }
    for (const auto& [name, value] : decision.headers) res.set_header(name, value);
    // For a POST, PUT or PATCH without Content-Length (curl -X PUT sends none) httplib waits
    // for a body until its read timeout, then answers 400 before any route sees it. Under
    // /api such a request is answered here at once: 405 for a wrong method, else 411.
    const bool bodiless = !req.has_header("Content-Length") && !req.has_header("Transfer-Encoding");
    const bool expects_body = req.method == "POST" || req.method == "PUT" || req.method == "PATCH";
    if (bodiless && expects_body && is_api(req.path)) {
      if (!api->answer_disallowed_method(req, res)) {
        send_error(res, 411, "a " + req.method + " needs a Content-Length header (send {} for the defaults)");
      }
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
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
  // itself; httplib's stop() would otherwise cut them at their next poll.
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
