// Access control (access.hpp): tokens, sessions, the CSRF guard, the throttles and CORS.
#include "http/access.hpp"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace cdnc::server {
namespace {

using std::chrono::seconds;
constexpr seconds kWindow{60};  ///< the throttles count over a sliding minute

//! Equal strings, in a time that depends on the lengths only, not on where they differ.
bool constant_time_equal(const std::string& a, const std::string& b) {
  const std::size_t n = std::max(a.size(), b.size());
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff = static_cast<unsigned char>(diff | (x ^ y));
  }
  return diff == 0;
}

std::string trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  return text.substr(first, text.find_last_not_of(" \t\r\n") - first + 1);
}

//! The value of cookie `name` in a Cookie header, or empty.
std::string cookie_value(const std::string& header, const std::string& name) {
  std::size_t at = 0;
  while (at < header.size()) {
    const std::size_t end = std::min(header.find(';', at), header.size());
    const std::string pair = trim(header.substr(at, end - at));
    if (pair.size() > name.size() && pair.compare(0, name.size(), name) == 0 && pair[name.size()] == '=') {
      return pair.substr(name.size() + 1);
    }
    at = end + 1;
  }
  return {};
}

//! scheme://host[:port] of a URL, or empty.
std::string origin_of(const std::string& url) {
  const auto scheme_end = url.find("://");
  if (scheme_end == std::string::npos) return {};
  const auto path = url.find('/', scheme_end + 3);
  return url.substr(0, path);
}

//! Drops the entries older than the window; the count that remains.
std::size_t prune(std::deque<AccessControl::Clock::time_point>& times, AccessControl::Clock::time_point now) {
  while (!times.empty() && now - times.front() >= kWindow) times.pop_front();
  return times.size();
}

long long seconds_until_free(const std::deque<AccessControl::Clock::time_point>& times,
                             AccessControl::Clock::time_point now) {
  const auto wait = std::chrono::ceil<seconds>(times.front() + kWindow - now).count();
  return std::max<long long>(wait, 1);
}

bool changes_something(const std::string& method) {
  return method == "POST" || method == "DELETE" || method == "PUT" || method == "PATCH";
}

bool needs_credentials(const std::string& method, const std::string& path) {
  if (path == "/metrics") return true;
  if (path == "/api/health" && (method == "GET" || method == "HEAD")) return false;
  return path == "/api" || path.rfind("/api/", 0) == 0;
}

//! The routes that queue work, which --max-runs-per-minute counts.
bool queues_work(const std::string& method, const std::string& path) {
  return method == "POST" && (path == "/api/runs" || path == "/api/compare" || path == "/api/studies" ||
                              path == "/api/simulate");
}

std::string read_token_file(const std::string& path, const char* flag) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(std::string(flag) + " " + path + " cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  std::string token = trim(text.str());
  if (token.empty()) throw std::invalid_argument(std::string(flag) + " " + path + " holds no token");
  return token;
}

AccessDecision refuse(int status, std::string message) {
  AccessDecision decision;
  decision.status = status;
  decision.message = std::move(message);
  return decision;
}

AccessDecision retry_later(std::string message, long long after) {
  AccessDecision decision = refuse(429, std::move(message));
  decision.headers.emplace_back("Retry-After", std::to_string(after));
  return decision;
}

}  // namespace

const char* role_name(Role role) {
  switch (role) {
    case Role::full: return "full";
    case Role::read: return "read";
    case Role::none: break;
  }
  return "none";
}

namespace {

//! Four decimal octets 0…255 separated by dots, and nothing else.
bool is_ipv4_literal(const std::string& text, int* first_octet = nullptr) {
  int octets = 0;
  std::size_t at = 0;
  while (at <= text.size()) {
    const std::size_t end = std::min(text.find('.', at), text.size());
    const std::string part = text.substr(at, end - at);
    if (part.empty() || part.size() > 3 || part.find_first_not_of("0123456789") != std::string::npos) return false;
    const int value = std::stoi(part);
    if (value > 255) return false;
    if (octets == 0 && first_octet) *first_octet = value;
    ++octets;
    at = end + 1;
    if (end == text.size()) break;
  }
  return octets == 4;
}

bool is_ip_literal(const std::string& name) {
  if (is_ipv4_literal(name)) return true;
  // "[v6]" as a Host header writes it; the inside only needs to be hex digits, colons and dots.
  return name.size() > 2 && name.front() == '[' && name.back() == ']' &&
         name.find_first_not_of("0123456789abcdefABCDEF:.", 1) == name.size() - 1;
}

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

}  // namespace

bool is_loopback_host(const std::string& host) {
  int first = -1;
  return host == "localhost" || host == "::1" || host == "[::1]" || (is_ipv4_literal(host, &first) && first == 127);
}

std::string host_name(const std::string& host) {
  std::string name = host;
  if (!name.empty() && name.front() == '[') {
    name = name.substr(0, name.find(']') == std::string::npos ? name.size() : name.find(']') + 1);
  } else if (const auto colon = name.find(':'); colon != std::string::npos) {
    name = name.substr(0, colon);
  }
  if (!name.empty() && name.back() == '.') name.pop_back();  // "localhost." is localhost
  return lower(name);
}

std::string random_token() {
  std::random_device device;  // /dev/urandom on Linux
  static constexpr char kHex[] = "0123456789abcdef";
  std::string token;
  for (int word = 0; word < 4; ++word) {
    std::uint32_t bits = device();
    for (int nibble = 0; nibble < 8; ++nibble, bits >>= 4) token.push_back(kHex[bits & 0xf]);
  }
  return token;
}

AccessConfig resolve_access(const ServerConfig& config, bool* generated) {
  AccessConfig access = config.access;
  if (!access.token_file.empty()) access.token = read_token_file(access.token_file, "--token-file");
  if (!access.read_token_file.empty()) {
    access.read_token = read_token_file(access.read_token_file, "--read-token-file");
  }
  if (access.token.empty()) {
    if (const char* env = std::getenv("CDNC_TOKEN")) access.token = trim(env);
  }
  if (access.read_token.empty()) {
    if (const char* env = std::getenv("CDNC_READ_TOKEN")) access.read_token = trim(env);
  }
  if (!access.token.empty() && access.token == access.read_token) {
    throw std::invalid_argument("the read token must differ from the full token");
  }
  if (access.no_auth) {
    access.token.clear();
    access.read_token.clear();
  }
  const bool open = access.token.empty() && access.read_token.empty();
  if (generated) *generated = false;
  if (open && !access.no_auth && !is_loopback_host(config.host)) {
    access.token = random_token();
    if (generated) *generated = true;
  }
  return access;
}

AccessControl::AccessControl(AccessConfig access, bool tls) : access_(std::move(access)), tls_(tls) {}

Role AccessControl::role_of_token(const std::string& token) const {
  // Both comparisons always run, so the time says nothing about which token matched.
  const bool full = !access_.token.empty() && constant_time_equal(token, access_.token);
  const bool read = !access_.read_token.empty() && constant_time_equal(token, access_.read_token);
  return full ? Role::full : read ? Role::read : Role::none;
}

std::optional<Role> AccessControl::session_role(const std::string& cookie, Clock::time_point now) {
  const std::string id = cookie_value(cookie, kCookieName);
  if (id.empty()) return std::nullopt;
  std::lock_guard lock(mutex_);
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    it = it->second.expires <= now ? sessions_.erase(it) : std::next(it);
  }
  const auto found = sessions_.find(id);
  if (found == sessions_.end()) return Role::none;
  return found->second.role;
}

bool AccessControl::same_origin(const AccessRequest& request) const {
  const std::string own = std::string(tls_ ? "https://" : "http://") + lower(request.host);
  if (!request.origin.empty()) return lower(request.origin) == own;
  if (!request.referer.empty()) return lower(origin_of(request.referer)) == own;
  return false;
}

bool AccessControl::listed_origin(const std::string& origin) const {
  return std::find(access_.cors_origins.begin(), access_.cors_origins.end(), origin) != access_.cors_origins.end();
}

bool AccessControl::host_allowed(const std::string& host) const {
  if (host.empty()) return true;  // HTTP/1.0 without Host: no browser sends that
  const std::string name = host_name(host);
  if (is_loopback_host(name) || is_ip_literal(name)) return true;  // an IP literal cannot be rebound
  return std::any_of(access_.allowed_hosts.begin(), access_.allowed_hosts.end(),
                     [&](const std::string& allowed) { return host_name(allowed) == name; });
}

long long AccessControl::throttled_for(const std::string& address, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  auto found = failures_.find(address);
  if (found == failures_.end()) return 0;
  if (prune(found->second, now) < static_cast<std::size_t>(access_.failures_per_minute)) return 0;
  return seconds_until_free(found->second, now);
}

namespace {

//! The entry of `address` in a throttle map, made room for: past kMaxTrackedAddresses the
//! entries with nothing in the window go, then (a flood of addresses) the one seen longest ago.
std::deque<AccessControl::Clock::time_point>& tracked(std::map<std::string, std::deque<AccessControl::Clock::time_point>>& map,
                                                      const std::string& address, AccessControl::Clock::time_point now) {
  if (auto found = map.find(address); found != map.end()) return found->second;
  if (map.size() >= kMaxTrackedAddresses) {
    for (auto it = map.begin(); it != map.end();) it = prune(it->second, now) == 0 ? map.erase(it) : std::next(it);
  }
  if (map.size() >= kMaxTrackedAddresses) {
    auto stalest = std::min_element(map.begin(), map.end(), [](const auto& a, const auto& b) {
      return a.second.back() < b.second.back();
    });
    map.erase(stalest);
  }
  return map[address];
}

}  // namespace

void AccessControl::record_failure(const std::string& address, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  auto& times = tracked(failures_, address, now);
  prune(times, now);
  times.push_back(now);
}

long long AccessControl::run_rate_wait(Role role, const std::string& address, Clock::time_point now) {
  if (access_.max_runs_per_minute <= 0) return 0;
  std::lock_guard lock(mutex_);
  auto& times = tracked(starts_, std::string(role_name(role)) + " " + address, now);
  if (prune(times, now) >= static_cast<std::size_t>(access_.max_runs_per_minute)) {
    return seconds_until_free(times, now);
  }
  times.push_back(now);
  return 0;
}

std::string AccessControl::new_session(Role role, Clock::time_point now) {
  std::string id = random_token() + random_token();  // 256 bits
  std::lock_guard lock(mutex_);
  // At most max_sessions_per_token a token: the oldest of this token's goes first.
  std::size_t held = 0;
  auto oldest = sessions_.end();
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    if (it->second.expires <= now) {
      it = sessions_.erase(it);
      continue;
    }
    if (it->second.role == role) {
      ++held;
      if (oldest == sessions_.end() || it->second.created < oldest->second.created) oldest = it;
    }
    ++it;
  }
  if (held >= static_cast<std::size_t>(std::max(1, access_.max_sessions_per_token)) && oldest != sessions_.end()) {
    sessions_.erase(oldest);
  }
  sessions_[id] = {role, now + access_.session_ttl, now};
  return id;
}

std::size_t AccessControl::session_count() const {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

AccessDecision AccessControl::sign_in(const std::string& token, const std::string& address, const std::string& next,
                                      Clock::time_point now) {
  const Role role = enabled() ? role_of_token(token) : Role::full;
  if (role == Role::none) {
    if (const long long wait = throttled_for(address, now)) {
      return retry_later("too many failed sign-ins from this address; try again later", wait);
    }
    record_failure(address, now);
    return refuse(401, "the token was not accepted");
  }
  AccessDecision signed_in = refuse(303, "");
  signed_in.role = role;
  std::string cookie = std::string(kCookieName) + "=" + new_session(role, now) +
                       "; HttpOnly; SameSite=Strict; Path=/; Max-Age=" + std::to_string(access_.session_ttl.count());
  if (tls_) cookie += "; Secure";
  // Only a path of this site: "/", "/#runs=…"; never "//elsewhere" nor a scheme.
  const bool local = !next.empty() && next[0] == '/' && (next.size() == 1 || (next[1] != '/' && next[1] != '\\')) &&
                     next.find_first_of("\r\n") == std::string::npos;
  signed_in.headers = {{"Set-Cookie", cookie}, {"Location", local ? next : "/"}, {"Cache-Control", "no-store"}};
  return signed_in;
}

std::string AccessControl::sign_out(const std::string& cookie) {
  const std::string id = cookie_value(cookie, kCookieName);
  if (!id.empty()) {
    std::lock_guard lock(mutex_);
    sessions_.erase(id);
  }
  std::string clear = std::string(kCookieName) + "=; HttpOnly; SameSite=Strict; Path=/; Max-Age=0";
  if (tls_) clear += "; Secure";
  return clear;
}

std::vector<std::pair<std::string, std::string>> AccessControl::cors_headers(const std::string& origin) const {
  if (origin.empty()) return {};
  if (std::find(access_.cors_origins.begin(), access_.cors_origins.end(), origin) == access_.cors_origins.end()) {
    return {};
  }
  return {{"Access-Control-Allow-Origin", origin},
          {"Vary", "Origin"},
          {"Access-Control-Expose-Headers", "Location, Retry-After, WWW-Authenticate"}};
}

AccessDecision AccessControl::decide(const AccessRequest& request, Clock::time_point now) {
  const auto cors = cors_headers(request.origin);
  if (request.preflight && !cors.empty()) {
    AccessDecision decision = refuse(204, "");
    decision.headers = cors;
    decision.headers.emplace_back("Access-Control-Allow-Methods", "GET, POST, DELETE");
    decision.headers.emplace_back("Access-Control-Allow-Headers", "Authorization, Content-Type, Last-Event-ID");
    decision.headers.emplace_back("Access-Control-Max-Age", "600");
    return decision;
  }
  AccessDecision decision = [&]() -> AccessDecision {
    // A browser's write from another site, in every mode (curl and scripts send no Origin).
    if (changes_something(request.method) && !request.origin.empty() && !same_origin(request) &&
        !listed_origin(request.origin)) {
      return refuse(403, "a cross-site " + request.method + " is refused: its Origin is neither this server's "
                         "nor a --cors-origin");
    }
    if (!enabled()) {
      if (!host_allowed(request.host)) {
        return refuse(403, "this server does not answer to that Host name: without a token it answers to its "
                           "loopback names, IP addresses and --allowed-host");
      }
      if (queues_work(request.method, request.path)) {
        if (const long long wait = run_rate_wait(Role::full, request.remote_addr, now)) {
          return retry_later("more than " + std::to_string(access_.max_runs_per_minute) +
                                 " runs a minute from this address", wait);
        }
      }
      return {true, Role::full, 0, {}, {}};
    }

    // Sign-in: GET /?token=T trades a valid token for a session cookie (a link an operator
    // shares; the dashboard's form POSTs to /sign-in instead).
    if (request.has_query_token) return sign_in(request.query_token, request.remote_addr, "/", now);
    if (!needs_credentials(request.method, request.path)) return {true, Role::none, 0, {}, {}};

    const std::string scheme = lower(request.authorization.substr(0, std::min<std::size_t>(7, request.authorization.size())));
    const bool bearer = scheme == "bearer ";
    const std::optional<Role> session = bearer ? std::nullopt : session_role(request.cookie, now);
    if (!bearer && (!session || *session == Role::none)) {
      // No credential, or a session this server does not hold (expired, or from before a
      // restart): not a guess, so not counted.
      AccessDecision missing = refuse(401, session ? "the session has expired or is unknown: sign in again"
                                                   : "this route needs a token: send Authorization: Bearer TOKEN, "
                                                     "or sign in at /?token=TOKEN");
      missing.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"cdnc\"");
      return missing;
    }
    const Role role = bearer ? role_of_token(trim(request.authorization.substr(7))) : *session;
    if (role == Role::none) {
      // A wrong token: counted; a right one is never throttled.
      if (const long long wait = throttled_for(request.remote_addr, now)) {
        return retry_later("too many failed authentications from this address; try again later", wait);
      }
      record_failure(request.remote_addr, now);
      AccessDecision wrong = refuse(401, "the token was not accepted");
      wrong.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"cdnc\", error=\"invalid_token\"");
      return wrong;
    }
    if (changes_something(request.method)) {
      if (!bearer && !same_origin(request)) {
        AccessDecision forbidden = refuse(403, "a cross-site " + request.method + " is refused: its Origin (or Referer) "
                                               "is not this server's");
        forbidden.role = role;
        return forbidden;
      }
      const bool sign_out = request.method == "DELETE" && request.path == "/api/session";
      if (role == Role::read && !sign_out) {
        AccessDecision forbidden = refuse(403, "the read token may read but not change: " + request.method +
                                               " needs the full token");
        forbidden.role = role;
        return forbidden;
      }
      if (queues_work(request.method, request.path)) {
        if (const long long wait = run_rate_wait(role, request.remote_addr, now)) {
          AccessDecision slow = retry_later("more than " + std::to_string(access_.max_runs_per_minute) +
                                                " runs a minute from this address", wait);
          slow.role = role;
          return slow;
        }
      }
    }
    return {true, role, 0, {}, {}};
  }();
  decision.headers.insert(decision.headers.end(), cors.begin(), cors.end());
  return decision;
}

}  // namespace cdnc::server
