// The side doors of issue 29, each reproduced as its attack and asserted shut: a refused
// request's body read as the next request, ambiguous framing, a stale cookie that locks its
// owner out, slow bodies without a token, DNS rebinding and cross-site writes, forged log lines,
// unbounded sessions, and /api/simulate beside the run limits.
#include <doctest/doctest.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <thread>

#include "server_process.hpp"

using namespace endpoint;

namespace {

constexpr const char* kToken = "door-test-full-token-0123456789";
constexpr const char* kReadToken = "door-test-read-token-0123456789";

//! A request that, if the server parsed it as the next request on the connection, would be
//! answered with a second status line.
const std::string kSmuggled = "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";

struct Exchange {
  std::string text;     ///< every byte the server sent
  bool closed = false;  ///< the server closed the connection
  int responses = 0;    ///< status lines in `text`
  int status = 0;       ///< the first response's status
};

//! Sends `request` on a fresh connection and reads until the server closes it or `timeout`.
Exchange exchange(int port, const std::string& request, std::chrono::milliseconds timeout = 5s) {
  Exchange result;
  const int fd = connect_raw(port);
  REQUIRE(fd >= 0);
  send_all(fd, request);
  result.text = read_until_close(fd, timeout, &result.closed);
  ::close(fd);
  for (std::size_t at = result.text.find("HTTP/1.1 "); at != std::string::npos;
       at = result.text.find("HTTP/1.1 ", at + 1)) {
    ++result.responses;
  }
  if (result.text.rfind("HTTP/1.1 ", 0) == 0) result.status = std::atoi(result.text.c_str() + 9);
  return result;
}

//! A POST whose body is the smuggled request, with the given extra header lines.
std::string post_smuggling(const std::string& path, const std::string& headers = "") {
  return "POST " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n" + headers +
         "Content-Length: " + std::to_string(kSmuggled.size()) + "\r\n\r\n" + kSmuggled;
}

bool has_header(const std::string& text, const std::string& line) {
  const auto head = text.substr(0, text.find("\r\n\r\n"));
  std::string lower_head = head, lower_line = line;
  for (auto* s : {&lower_head, &lower_line}) {
    std::transform(s->begin(), s->end(), s->begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  }
  return lower_head.find("\r\n" + lower_line + "\r\n") != std::string::npos;
}

httplib::Headers bearer(const std::string& token) { return {{"Authorization", "Bearer " + token}}; }

}  // namespace

TEST_CASE("a refused request's body is never read as the next request: one answer, Connection: close, closed") {
  ServerProcess server({"--token", kToken, "--read-token", kReadToken});
  const int port = server.port();
  struct Case {
    std::string what;
    std::string request;
    int status;
  };
  const std::vector<Case> cases = {
      {"no token (401)", post_smuggling("/api/runs"), 401},
      {"a wrong token (401)", post_smuggling("/api/runs", "Authorization: Bearer wrong\r\n"), 401},
      {"the read token (403)", post_smuggling("/api/runs", "Authorization: Bearer " + std::string(kReadToken) + "\r\n"), 403},
      {"cross-site (403)", post_smuggling("/api/runs", "Authorization: Bearer " + std::string(kToken) +
                                                           "\r\nOrigin: http://evil.example\r\n"), 403},
      {"a static path (405)", post_smuggling("/index.html"), 405},
      {"an unknown API path (404)", post_smuggling("/api/nothing-here", "Authorization: Bearer " + std::string(kToken) + "\r\n"), 404},
      {"a form-encoded body (415)",
       "POST /api/paths/preview HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer " + std::string(kToken) + "\r\n" +
           "Content-Type: application/x-www-form-urlencoded\r\nContent-Length: " +
           std::to_string(kSmuggled.size()) + "\r\n\r\n" + kSmuggled, 415},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    const Exchange answer = exchange(port, c.request);
    CHECK(answer.status == c.status);
    CHECK_MESSAGE(answer.responses == 1, answer.text);
    CHECK(answer.closed);
    CHECK(has_header(answer.text, "Connection: close"));
  }
  // A request that is let through still keeps its connection for the next one.
  const Exchange kept = exchange(port, "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n" + kSmuggled, 1500ms);
  CHECK(kept.responses == 2);
}

TEST_CASE("ambiguous framing is a 400 and the connection is closed") {
  ServerProcess server;
  const int port = server.port();
  const std::string start = "POST /api/paths/preview HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n";
  const std::string body = "{}";
  struct Case {
    std::string what;
    std::string request;
  };
  const std::vector<Case> cases = {
      {"two different Content-Lengths", start + "Content-Length: 2\r\nContent-Length: 40\r\n\r\n" + body + kSmuggled},
      {"two equal Content-Lengths", start + "Content-Length: 2\r\nContent-Length: 2\r\n\r\n" + body + kSmuggled},
      {"Content-Length with Transfer-Encoding",
       start + "Content-Length: 2\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n" + kSmuggled},
      {"a non-numeric Content-Length", start + "Content-Length: abc\r\n\r\n" + kSmuggled},
      {"a signed Content-Length", start + "Content-Length: +2\r\n\r\n" + body + kSmuggled},
      {"a Transfer-Encoding other than chunked", start + "Transfer-Encoding: gzip, chunked\r\n\r\n" + kSmuggled},
      {"a header line ending in a bare LF",
       start + "Transfer-Encoding: chunked\nContent-Length: 2\r\n\r\n" + body + kSmuggled},
      {"a folded header line", start + "X-Note: a\r\n folded\r\nContent-Length: 2\r\n\r\n" + body + kSmuggled},
      {"a GET with a body", "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: " +
                                std::to_string(kSmuggled.size()) + "\r\n\r\n" + kSmuggled},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    const Exchange answer = exchange(port, c.request);
    CHECK(answer.status == 400);
    CHECK_MESSAGE(answer.responses == 1, answer.text);
    CHECK(answer.closed);
  }
}

TEST_CASE("only wrong tokens count against an address: a stale cookie is a plain 401, a right token always passes") {
  ServerProcess server({"--token", kToken, "--auth-failures", "3"});
  auto client = server.client();
  // A tab left open across a restart: its cookie names a session the server does not hold.
  for (int i = 0; i < 12; ++i) {
    auto stale = client->Get("/api/runs", {{"Cookie", "cdnc_session=from-before-the-restart"}});
    REQUIRE(stale);
    CHECK(stale->status == 401);
  }
  auto right = client->Get("/api/runs", bearer(kToken));
  REQUIRE(right);
  CHECK(right->status == 200);
  // Wrong tokens are counted and throttled …
  for (int i = 0; i < 3; ++i) {
    auto wrong = client->Get("/api/runs", bearer("wrong"));
    REQUIRE(wrong);
    CHECK(wrong->status == 401);
  }
  auto throttled = client->Get("/api/runs", bearer("wrong"));
  REQUIRE(throttled);
  CHECK(throttled->status == 429);
  // … but the right token from the same address is not refused, nor is the scheme's case.
  auto still = client->Get("/api/runs", {{"Authorization", std::string("bearer ") + kToken}});
  REQUIRE(still);
  CHECK(still->status == 200);
}

TEST_CASE("1000 slow-body connections without a token leave /api/health under 250 ms") {
  ServerProcess server({"--token", kToken});
  raise_open_file_limit();
  const int port = server.port();
  const int count = sanitized_build() ? 200 : 1000;
  std::vector<int> sockets;
  for (int i = 0; i < count; ++i) {
    const int fd = connect_raw(port);
    if (fd < 0) break;
    // Heads that promise a body that never comes: a static path, an API route, a path no route takes.
    const char* paths[] = {"/index.html", "/api/runs", "/api/nothing"};
    send_all(fd, std::string("POST ") + paths[i % 3] + " HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                 "Content-Length: 100000\r\n\r\n{");
    sockets.push_back(fd);
  }
  CHECK(static_cast<int>(sockets.size()) == count);
  std::this_thread::sleep_for(300ms);
  const std::vector<double> latencies = request_latencies(port, "/api/health", 20);
  REQUIRE(latencies.size() == 20);
  const double worst = *std::max_element(latencies.begin(), latencies.end());
  MESSAGE("GET /api/health with " << count << " slow bodies held open: median " << percentile(latencies, 50)
                                  << " ms, worst " << worst << " ms");
  CHECK_TIMING(worst < latency_budget_ms(), "worst " << worst << " ms");
  // Every one was answered at once and closed, none waits for its body.
  int answered = 0;
  for (const int fd : sockets) {
    bool closed = false;
    const std::string text = read_until_close(fd, 100ms, &closed);
    if (text.rfind("HTTP/1.1 4", 0) == 0) ++answered;
    ::close(fd);
  }
  CHECK(answered == static_cast<int>(sockets.size()));
}

TEST_CASE("without a token, a Host outside the allow-list is a 403 (DNS rebinding); with a token the token guards") {
  ServerProcess open({"--allowed-host", "dash.lab.example"});
  const std::string port = std::to_string(open.port());
  auto client = open.client();
  for (const std::string& host : std::vector<std::string>{"evil.example", "evil.example:" + port, "127.evil.example", "localhost.evil.example"}) {
    CAPTURE(host);
    auto refused = client->Get("/api/runs", {{"Host", host}});
    REQUIRE(refused);
    CHECK(refused->status == 403);
    auto deleted = client->Delete("/api/runs/1", {{"Host", host}});
    REQUIRE(deleted);
    CHECK(deleted->status == 403);
  }
  for (const std::string& host : std::vector<std::string>{"localhost:" + port, "127.0.0.1:" + port, "[::1]:" + port, "dash.lab.example:" + port,
                                 "DASH.lab.example", "192.0.2.7:" + port}) {
    CAPTURE(host);
    auto allowed = client->Get("/api/runs", {{"Host", host}});
    REQUIRE(allowed);
    CHECK(allowed->status == 200);
  }
  ServerProcess guarded({"--token", kToken});
  auto with_token = guarded.client();
  auto by_name = with_token->Get("/api/runs", {{"Host", "cdnc.lab.example"}, {"Authorization", std::string("Bearer ") + kToken}});
  REQUIRE(by_name);
  CHECK(by_name->status == 200);
}

TEST_CASE("a write whose Origin is not the server's own nor a --cors-origin is a 403 in every mode") {
  ServerProcess open({"--cors-origin", "http://friend.example"});
  auto client = open.client();
  const std::string own = "http://127.0.0.1:" + std::to_string(open.port());
  const std::string body = R"({"trajectory": {"kind": "circle"}})";
  const auto post = [&](const httplib::Headers& headers, const char* type = "application/json") {
    auto result = client->Post("/api/paths/preview", headers, body, type);
    REQUIRE(result);
    return result->status;
  };
  CHECK(post({{"Origin", "http://evil.example"}}) == 403);
  CHECK(post({{"Origin", "null"}}) == 403);
  CHECK(post({{"Origin", own}}) == 200);
  CHECK(post({{"Origin", "http://friend.example"}}) == 200);
  CHECK(post({}) == 200);  // curl and scripts send no Origin
  // What a page on another site can send without a preflight is never read as JSON.
  CHECK(post({}, "application/x-www-form-urlencoded") == 415);
  CHECK(post({}, "text/plain") == 415);
  ServerProcess guarded({"--token", kToken});
  auto with_token = guarded.client();
  auto cross = with_token->Post("/api/paths/preview", {{"Authorization", std::string("Bearer ") + kToken}, {"Origin", "http://evil.example"}},
                                body, "application/json");
  REQUIRE(cross);
  CHECK(cross->status == 403);
}

TEST_CASE("control characters in a path are a 400 and never reach the log as they are") {
  ServerProcess server;
  const int port = server.port();
  const Exchange forged = exchange(port, "GET /api/x%0aaudit:%20127.0.0.1%20role=full%20DELETE%20/api/runs/1%20-%3E%20204 HTTP/1.1\r\n"
                                         "Host: 127.0.0.1\r\nConnection: close\r\n\r\n");
  CHECK(forged.status == 400);
  const Exchange nul = exchange(port, "GET /index.html%00.js HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  CHECK(nul.status == 400);
  CHECK(nul.text.find("text/javascript") == std::string::npos);
  std::this_thread::sleep_for(200ms);
  const std::string log = server.log();
  CHECK(log.find("\naudit:") == std::string::npos);
  CHECK(log.find("\\x0aaudit:") != std::string::npos);
}

TEST_CASE("sessions: capped per token, signed out by DELETE /api/session, signed in by POST, role shown") {
  ServerProcess server({"--token", kToken, "--read-token", kReadToken});
  auto client = server.client();
  const std::string own = "http://127.0.0.1:" + std::to_string(server.port());
  const auto cookie_of = [](const httplib::Result& result) {
    const std::string set = result->get_header_value("Set-Cookie");
    return set.substr(0, set.find(';'));
  };
  std::vector<std::string> cookies;
  for (int i = 0; i < 70; ++i) {
    auto signed_in = client->Get(std::string("/?token=") + kToken);
    REQUIRE(signed_in);
    REQUIRE(signed_in->status == 303);
    cookies.push_back(cookie_of(signed_in));
  }
  const auto status_with = [&](const std::string& cookie) {
    auto result = client->Get("/api/runs", {{"Cookie", cookie}});
    REQUIRE(result);
    return result->status;
  };
  CHECK(status_with(cookies.front()) == 401);  // the oldest beyond the cap of 64 went
  CHECK(status_with(cookies.back()) == 200);
  // Sign-out ends the session.
  auto out = client->Delete("/api/session", {{"Cookie", cookies.back()}, {"Origin", own}});
  REQUIRE(out);
  CHECK(out->status == 204);
  CHECK(out->get_header_value("Set-Cookie").find("Max-Age=0") != std::string::npos);
  CHECK(status_with(cookies.back()) == 401);
  // Sign-in by POST keeps the link it interrupted, and only a path of this site.
  auto posted = client->Post("/sign-in", {{"Origin", own}}, std::string("token=") + kReadToken + "&next=%2F%23runs%3D3",
                             "application/x-www-form-urlencoded");
  REQUIRE(posted);
  CHECK(posted->status == 303);
  CHECK(posted->get_header_value("Location") == "/#runs=3");
  const std::string read_cookie = cookie_of(posted);
  auto role = client->Get("/api/session", {{"Cookie", read_cookie}});
  REQUIRE(role);
  CHECK(body_json(role)["role"] == "read");
  CHECK(role->get_header_value("Cache-Control") == "no-store");
  auto elsewhere = client->Post("/sign-in", {{"Origin", own}}, std::string("token=") + kToken + "&next=%2F%2Fevil.example",
                                "application/x-www-form-urlencoded");
  REQUIRE(elsewhere);
  CHECK(elsewhere->get_header_value("Location") == "/");
  // The read role may sign out, though it may not otherwise DELETE.
  auto read_out = client->Delete("/api/session", {{"Cookie", read_cookie}, {"Origin", own}});
  REQUIRE(read_out);
  CHECK(read_out->status == 204);
}

TEST_CASE("POST /api/simulate counts against --max-runs-per-minute") {
  ServerProcess server({"--max-runs-per-minute", "2"});
  auto client = server.client();
  const std::string body = R"({"trajectory": {"duration": 0.5}, "controller": {"kind": "kanayama"}})";
  std::vector<int> statuses;
  for (int i = 0; i < 3; ++i) {
    auto result = client->Post("/api/simulate", body, "application/json");
    REQUIRE(result);
    statuses.push_back(result->status);
  }
  CHECK(statuses == std::vector<int>{200, 200, 429});
}

TEST_CASE("answers written by the connection front carry the security headers") {
  ServerProcess server;
  const Exchange long_uri = exchange(server.port(), "GET /" + std::string(9000, 'a') + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  CHECK(long_uri.status == 414);
  CHECK(has_header(long_uri.text, "X-Content-Type-Options: nosniff"));
  CHECK(has_header(long_uri.text, "X-Frame-Options: DENY"));
  auto client = server.client();
  auto health = client->Get("/api/health");
  REQUIRE(health);
  CHECK(health->get_header_value("Cache-Control") == "no-store");
}
