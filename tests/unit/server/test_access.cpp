// AccessControl::decide as the table of cases it was written as: for each configuration and
// request, whether it passes, with which role, or which status answers it.
#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "http/access.hpp"

using namespace cdnc::server;

namespace {

enum class Mode { open, tokens };

struct Case {
  const char* name;
  Mode mode;
  AccessRequest request;
  bool allowed;
  Role role;
  int status;  ///< when not allowed
};

AccessConfig config_of(Mode mode) {
  AccessConfig c;
  if (mode == Mode::tokens) {
    c.token = "full-secret";
    c.read_token = "read-secret";
  }
  c.cors_origins = {"https://partner.example"};
  c.allowed_hosts = {"robots.lab"};
  return c;
}

AccessRequest req(std::string method, std::string path, std::string authorization = {}, std::string origin = {},
                  std::string host = "127.0.0.1:8080") {
  AccessRequest r;
  r.method = std::move(method);
  r.path = std::move(path);
  r.remote_addr = "10.0.0.7";
  r.authorization = std::move(authorization);
  r.origin = std::move(origin);
  r.host = std::move(host);
  return r;
}

AccessRequest preflight(std::string origin) {
  AccessRequest r = req("OPTIONS", "/api/runs", {}, std::move(origin));
  r.preflight = true;
  return r;
}

AccessRequest with_referer(AccessRequest r, std::string referer) {
  r.referer = std::move(referer);
  return r;
}

}  // namespace

TEST_CASE("AccessControl::decide: the table of cases") {
  const std::string full = "Bearer full-secret", read = "Bearer read-secret";
  const std::vector<Case> cases = {
      // No token configured (a loopback bind): everything passes with the full role...
      {"open: a read", Mode::open, req("GET", "/api/runs"), true, Role::full, 0},
      {"open: a write without Origin (curl)", Mode::open, req("POST", "/api/runs"), true, Role::full, 0},
      {"open: a write from this server's page", Mode::open,
       req("POST", "/api/runs", {}, "http://127.0.0.1:8080"), true, Role::full, 0},
      {"open: a write from a listed origin", Mode::open, req("DELETE", "/api/runs/1", {}, "https://partner.example"),
       true, Role::full, 0},
      // ... but a cross-site write and a rebound Host name are refused.
      {"open: a write from another site", Mode::open, req("POST", "/api/runs", {}, "https://evil.example"), false,
       Role::none, 403},
      {"open: an unknown Host name (DNS rebinding)", Mode::open,
       req("GET", "/api/runs", {}, {}, "evil.example:8080"), false, Role::none, 403},
      {"open: an --allowed-host", Mode::open, req("GET", "/api/runs", {}, {}, "robots.lab:8080"), true, Role::full, 0},
      {"open: localhost", Mode::open, req("GET", "/api/runs", {}, {}, "localhost:8080"), true, Role::full, 0},
      // Tokens: public routes, then credentials.
      {"tokens: health is public", Mode::tokens, req("GET", "/api/health"), true, Role::none, 0},
      {"tokens: static files are public", Mode::tokens, req("GET", "/js/app.js"), true, Role::none, 0},
      {"tokens: /metrics needs a token", Mode::tokens, req("GET", "/metrics"), false, Role::none, 401},
      {"tokens: no credential", Mode::tokens, req("GET", "/api/runs"), false, Role::none, 401},
      {"tokens: a wrong token", Mode::tokens, req("GET", "/api/runs", "Bearer guess"), false, Role::none, 401},
      {"tokens: the full token reads", Mode::tokens, req("GET", "/api/runs", full), true, Role::full, 0},
      {"tokens: the scheme in any case", Mode::tokens, req("GET", "/api/runs", "bEaReR full-secret"), true,
       Role::full, 0},
      {"tokens: the full token writes", Mode::tokens, req("POST", "/api/runs", full), true, Role::full, 0},
      {"tokens: the read token reads", Mode::tokens, req("GET", "/api/runs/1", read), true, Role::read, 0},
      {"tokens: the read token may not write", Mode::tokens, req("POST", "/api/runs", read), false, Role::read, 403},
      {"tokens: the read token may not delete", Mode::tokens, req("DELETE", "/api/runs/1", read), false, Role::read,
       403},
      {"tokens: the read token may sign out", Mode::tokens, req("DELETE", "/api/session", read), true, Role::read, 0},
      {"tokens: a cross-site write, even with the token", Mode::tokens,
       req("POST", "/api/runs", full, "https://evil.example"), false, Role::none, 403},
      {"tokens: an unknown session cookie", Mode::tokens,
       [] {
         AccessRequest r = req("GET", "/api/runs");
         r.cookie = "cdnc_session=nope";
         return r;
       }(),
       false, Role::none, 401},
      {"tokens: any Host name (the token is the guard)", Mode::tokens,
       req("GET", "/api/runs", full, {}, "evil.example:8080"), true, Role::full, 0},
      {"tokens: a write with Referer of another site but a bearer token", Mode::tokens,
       with_referer(req("POST", "/api/runs", full), "https://evil.example/page"), true, Role::full, 0},
      // CORS preflights from a listed origin are answered here; others go on to the rules.
      {"preflight from a listed origin", Mode::tokens, preflight("https://partner.example"), false, Role::none, 204},
      {"preflight from another origin", Mode::tokens, preflight("https://evil.example"), false, Role::none, 401},
  };
  for (const Case& c : cases) {
    CAPTURE(c.name);
    AccessControl access(config_of(c.mode), false);
    const AccessDecision d = access.decide(c.request);
    CHECK(d.allowed == c.allowed);
    CHECK(d.role == c.role);
    if (!c.allowed) {
      CHECK(d.status == c.status);
      if (c.status != 204) CHECK_FALSE(d.message.empty());
    }
  }
}

TEST_CASE("AccessControl::decide: a wrong token is throttled per address, a right one never") {
  AccessConfig config = config_of(Mode::tokens);
  config.failures_per_minute = 3;
  AccessControl access(config, false);
  const auto now = AccessControl::Clock::now();
  for (int i = 0; i < 3; ++i) CHECK(access.decide(req("GET", "/api/runs", "Bearer guess"), now).status == 401);
  const AccessDecision throttled = access.decide(req("GET", "/api/runs", "Bearer guess"), now);
  CHECK(throttled.status == 429);
  CHECK(std::any_of(throttled.headers.begin(), throttled.headers.end(),
                    [](const auto& h) { return h.first == "Retry-After"; }));
  CHECK(access.decide(req("GET", "/api/runs", "Bearer full-secret"), now).allowed);
  // Another address is not held up, and a minute later this one may try again.
  AccessRequest other = req("GET", "/api/runs", "Bearer guess");
  other.remote_addr = "10.0.0.8";
  CHECK(access.decide(other, now).status == 401);
  CHECK(access.decide(req("GET", "/api/runs", "Bearer guess"), now + std::chrono::seconds(61)).status == 401);
}

TEST_CASE("AccessControl::decide: --max-runs-per-minute counts the POSTs that queue work") {
  AccessConfig config = config_of(Mode::open);
  config.max_runs_per_minute = 2;
  AccessControl access(config, false);
  const auto now = AccessControl::Clock::now();
  CHECK(access.decide(req("POST", "/api/runs"), now).allowed);
  CHECK(access.decide(req("POST", "/api/studies"), now).allowed);
  CHECK(access.decide(req("GET", "/api/runs"), now).allowed);  // reads are not counted
  CHECK(access.decide(req("POST", "/api/runs"), now).status == 429);
  CHECK(access.decide(req("POST", "/api/runs"), now + std::chrono::seconds(61)).allowed);
}

TEST_CASE("AccessControl: a session from GET /?token= carries the token's role") {
  AccessControl access(config_of(Mode::tokens), false);
  AccessRequest sign_in = req("GET", "/");
  sign_in.query_token = "read-secret";
  sign_in.has_query_token = true;
  const AccessDecision signed_in = access.decide(sign_in);
  CHECK(signed_in.status == 303);
  std::string cookie;
  for (const auto& [name, value] : signed_in.headers) {
    if (name == "Set-Cookie") cookie = value.substr(0, value.find(';'));
  }
  REQUIRE_FALSE(cookie.empty());
  AccessRequest read = req("GET", "/api/runs");
  read.cookie = cookie;
  const AccessDecision d = access.decide(read);
  CHECK(d.allowed);
  CHECK(d.role == Role::read);
  // A cookie-authorised write needs this server's Origin (the CSRF guard); the read role is
  // refused anyway, with its role known.
  AccessRequest write = req("POST", "/api/runs");
  write.cookie = cookie;
  CHECK(access.decide(write).status == 403);
  CHECK(access.session_count() == 1);
}

TEST_CASE("is_loopback_host: exactly 127.0.0.0/8 as a dotted quad, ::1 and localhost") {
  struct Host {
    const char* host;
    bool loopback;
  };
  const Host hosts[] = {
      {"127.0.0.1", true},          {"127.1.2.3", true},           {"127.255.255.255", true},
      {"localhost", true},          {"::1", true},                 {"[::1]", true},
      {"127.evil.example", false},  {"127.0.0.1.nip.io", false},   {"127.0.0", false},
      {"127.0.0.1.", false},        {"127.0.0.256", false},        {"128.0.0.1", false},
      {"10.0.0.1", false},          {"localhost.evil", false},     {"evil-localhost", false},
      {"", false},                  {"::2", false},                {"[::1]:8080", false},
  };
  for (const Host& h : hosts) {
    CAPTURE(h.host);
    CHECK(is_loopback_host(h.host) == h.loopback);
  }
  // A Host header is reduced to its name first: the port goes, a final dot goes, case folds.
  CHECK(host_name("LOCALHOST.:8080") == "localhost");
  CHECK(host_name("[::1]:8080") == "[::1]");
  CHECK(host_name("127.0.0.1:80") == "127.0.0.1");
  CHECK(is_loopback_host(host_name("127.evil.example:8080")) == false);
}

TEST_CASE("AccessControl: the throttle remembers at most kMaxTrackedAddresses, forgetting the stalest") {
  AccessConfig config = config_of(Mode::tokens);
  config.failures_per_minute = 3;
  AccessControl access(config, false);
  const auto start = AccessControl::Clock::now();
  AccessRequest first = req("GET", "/api/runs", "Bearer guess");
  first.remote_addr = "192.0.2.1";
  for (int i = 0; i < 3; ++i) CHECK(access.decide(first, start).status == 401);
  REQUIRE(access.decide(first, start).status == 429);
  // A flood of other addresses, each with one wrong token, fills the map to its bound ...
  AccessRequest other = req("GET", "/api/runs", "Bearer guess");
  for (std::size_t i = 1; i < kMaxTrackedAddresses; ++i) {
    other.remote_addr = "10." + std::to_string(i / 65536) + "." + std::to_string(i / 256 % 256) + "." +
                        std::to_string(i % 256);
    REQUIRE(access.decide(other, start + std::chrono::seconds(1)).status == 401);
  }
  // ... which still holds the first address ...
  CHECK(access.decide(first, start + std::chrono::seconds(2)).status == 429);
  // ... until one more address arrives: the stalest entry (the first address's) is forgotten.
  other.remote_addr = "198.51.100.1";
  CHECK(access.decide(other, start + std::chrono::seconds(3)).status == 401);
  CHECK(access.decide(first, start + std::chrono::seconds(4)).status == 401);
  // A right token passes throughout, whatever the map holds.
  CHECK(access.decide(req("GET", "/api/runs", "Bearer full-secret"), start + std::chrono::seconds(4)).allowed);
}
