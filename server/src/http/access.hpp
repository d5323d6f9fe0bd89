#pragma once
// Who may do what (private to cdnc_server). Every request passes decide() before any route:
//
//  - Credentials: `Authorization: Bearer TOKEN` (the scheme in any case), or the session cookie
//    that `POST /sign-in` (form field `token`) or `GET /?token=TOKEN` sets. The full token grants
//    everything; the read token may read but not change (a POST or DELETE with it is a 403).
//    Tokens are compared in constant time. `GET /api/session` says the role, `DELETE
//    /api/session` signs out.
//  - What needs them: every /api/* route but GET /api/health, and /metrics. Static files stay
//    public: they hold no data. With no token configured (a loopback bind) nothing is asked.
//  - Sessions: a random id (never the token) that carries the token's role, held in memory,
//    expiring after the configured time and gone on restart, at most max_sessions_per_token a
//    token (a new sign-in drops that token's oldest). An unknown or expired cookie is a plain
//    401, not a failure: a tab left open across a restart must not lock its owner out.
//  - Writes: a POST or DELETE whose Origin is neither the server's own nor a --cors-origin is a
//    403 in every mode; a cookie-authorised one needs an Origin (or Referer) that is the
//    server's own (the CSRF guard). Requests without Origin (curl, scripts) are not browsers.
//  - Host: with no token configured, a Host header that is not an IP literal, a loopback name,
//    the bound address or an --allowed-host is a 403 (DNS rebinding).
//  - Throttles: wrong tokens per client address (a sliding minute; past the limit, a wrong
//    token from that address is a 429; a right one always passes), and optionally the runs a
//    (role, address) may queue per minute. Both maps hold at most kMaxTrackedAddresses.
//  - CORS: only for the origins named; a preflight from one of them is answered here.
//
// The class holds no HTTP types beyond plain strings, so its rules read as a table of cases.

#include <chrono>
#include <cstddef>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cdnc/server/server_config.hpp"

namespace cdnc::server {

enum class Role { none, read, full };
const char* role_name(Role role);

//! What decide() needs of a request, copied out of it.
struct AccessRequest {
  std::string method;
  std::string path;
  std::string remote_addr;
  std::string authorization;  ///< the Authorization header, or empty
  std::string cookie;         ///< the Cookie header, or empty
  std::string origin;         ///< the Origin header, or empty
  std::string referer;        ///< the Referer header, or empty
  std::string host;           ///< the Host header, or empty
  std::string query_token;    ///< `?token=` of `GET /`, or empty
  bool has_query_token = false;
  bool preflight = false;     ///< OPTIONS with Access-Control-Request-Method
};

//! Addresses each throttle map remembers at most; beyond, the stalest is forgotten.
inline constexpr std::size_t kMaxTrackedAddresses = 10000;

//! What to do with a request: let it through (with the role it has) or answer it here.
struct AccessDecision {
  bool allowed = false;
  Role role = Role::none;
  int status = 0;  ///< when not allowed: 204 (preflight), 303 (signed in), 401, 403 or 429
  std::string message;
  std::vector<std::pair<std::string, std::string>> headers;  ///< to add to the response
};

class AccessControl {
 public:
  using Clock = std::chrono::steady_clock;

  //! `access` as resolved (tokens read, generated if needed); `tls`: the server speaks HTTPS.
  AccessControl(AccessConfig access, bool tls);

  //! False when no token is configured: every request is let through with the full role.
  bool enabled() const { return !access_.token.empty() || !access_.read_token.empty(); }

  AccessDecision decide(const AccessRequest& request, Clock::time_point now = Clock::now());

  //! Trades a token for a session: 303 to `next` (a same-site path) with the cookie, 401 for a
  //! wrong token (counted), 429 while the address is throttled and the token is wrong.
  AccessDecision sign_in(const std::string& token, const std::string& address, const std::string& next,
                         Clock::time_point now = Clock::now());
  //! Ends the session the Cookie header names (if any); the Set-Cookie header that clears it.
  std::string sign_out(const std::string& cookie);
  //! Sessions held (all tokens).
  std::size_t session_count() const;

  //! CORS headers for a response to a request with this Origin (none unless it is listed).
  std::vector<std::pair<std::string, std::string>> cors_headers(const std::string& origin) const;

  static constexpr const char* kCookieName = "cdnc_session";

 private:
  struct Session {
    Role role;
    Clock::time_point expires;
    Clock::time_point created;
  };

  Role role_of_token(const std::string& token) const;
  std::optional<Role> session_role(const std::string& cookie, Clock::time_point now);
  bool same_origin(const AccessRequest& request) const;
  bool listed_origin(const std::string& origin) const;
  bool host_allowed(const std::string& host) const;
  //! Seconds until the address may try again, or 0.
  long long throttled_for(const std::string& address, Clock::time_point now);
  void record_failure(const std::string& address, Clock::time_point now);
  //! Seconds to wait when the (role, address) has queued its runs of this minute, or 0.
  long long run_rate_wait(Role role, const std::string& address, Clock::time_point now);
  std::string new_session(Role role, Clock::time_point now);

  const AccessConfig access_;
  const bool tls_;
  mutable std::mutex mutex_;
  std::map<std::string, Session> sessions_;
  std::map<std::string, std::deque<Clock::time_point>> failures_;
  std::map<std::string, std::deque<Clock::time_point>> starts_;
};

//! True for an IPv4 address in 127.0.0.0/8 (dotted quad, exactly), ::1 and localhost.
bool is_loopback_host(const std::string& host);

//! The name part of a Host header ("example.org:8080" → "example.org", "[::1]:80" → "[::1]"),
//! lower case.
std::string host_name(const std::string& host);

//! A random token of 32 hex digits (128 bits) from the system's random device.
std::string random_token();

//! The token files and environment read, and a token generated for a non-loopback bind with
//! none configured (unless no_auth): the access part of `config` as the server uses it.
//! Throws std::invalid_argument naming the file or flag when a token cannot be read or is empty.
AccessConfig resolve_access(const ServerConfig& config, bool* generated);

}  // namespace cdnc::server
