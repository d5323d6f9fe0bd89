// Every error class of the API: 400 naming the field, 413, 404 and 405.
#include <doctest/doctest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "server_process.hpp"

using namespace endpoint;

namespace {

struct Expected {
  int status;
  json field;  ///< the dotted path, or null
};

void check_error(const httplib::Result& result, const Expected& expected) {
  REQUIRE(result);
  CHECK(result->status == expected.status);
  CHECK(result->get_header_value("Content-Type") == "application/json");
  const json doc = body_json(result);
  REQUIRE(doc.is_object());
  CHECK(doc["error"].is_string());
  CHECK_FALSE(doc["error"].get<std::string>().empty());
  CHECK(doc.contains("field"));
  CHECK(doc["field"] == expected.field);
  if (doc.contains("errors")) {  // every invalid field; the first is error/field
    REQUIRE(doc["errors"].is_array());
    REQUIRE_FALSE(doc["errors"].empty());
    CHECK(doc["errors"][0]["field"] == doc["field"]);
    CHECK(doc["errors"][0]["message"] == doc["error"]);
  }
}

json with_weights(std::size_t count) {
  json body = {{"trajectory", {{"duration", 0.8}}}};
  body["weights"] = json::array();
  for (std::size_t i = 0; i < count; ++i) body["weights"].push_back(0.1);
  return body;
}

//! Sends `request` as written (no header added) and returns the whole response.
std::string raw_exchange(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  REQUIRE(fd >= 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0);
  REQUIRE(::send(fd, request.data(), request.size(), 0) == static_cast<ssize_t>(request.size()));
  std::string response;
  char buffer[4096];
  for (ssize_t n; (n = ::recv(fd, buffer, sizeof buffer, 0)) > 0;) response.append(buffer, static_cast<std::size_t>(n));
  ::close(fd);
  return response;
}

}  // namespace

TEST_CASE("bad configurations are 400 with the dotted field") {
  ServerProcess server;
  auto client = server.client();
  auto post = [&](const std::string& path, const std::string& body) {
    return client->Post(path.c_str(), body, "application/json");
  };

  SUBCASE("malformed JSON") {
    check_error(post("/api/runs", R"({"robot": {"mass": 1)"), {400, nullptr});
    check_error(post("/api/simulate", "not json"), {400, nullptr});
    check_error(post("/api/runs", "[1, 2]"), {400, nullptr});
  }
  SUBCASE("a wrong type") {
    check_error(post("/api/runs", R"({"robot": {"mass": "heavy"}})"), {400, "robot.mass"});
    check_error(post("/api/runs", R"({"pso": {"particles": 2.5}})"), {400, "pso.particles"});
    check_error(post("/api/runs", R"({"realtime_factor": "fast"})"), {400, "realtime_factor"});
  }
  SUBCASE("a value out of range") {
    check_error(post("/api/runs", R"({"pso": {"particles": 0}})"), {400, "pso.particles"});
    check_error(post("/api/runs", R"({"sample_time": 0})"), {400, "sample_time"});
    check_error(post("/api/runs", R"({"robot": {"mass": -1}})"), {400, "robot.mass"});
    check_error(post("/api/runs", R"({"realtime_factor": -1})"), {400, "realtime_factor"});
    check_error(post("/api/runs", R"({"realtime_factor": 1e6})"), {400, "realtime_factor"});
    // 120 s of trajectory at 0.01× real time would take hours.
    check_error(post("/api/runs", R"({"realtime_factor": 0.01})"), {400, "realtime_factor"});
  }
  SUBCASE("NaN or infinity") {
    // JSON has no NaN literal, and 1e999 does not fit a double: both are rejected as input.
    check_error(post("/api/runs", R"({"robot": {"mass": NaN}})"), {400, nullptr});
    check_error(post("/api/runs", R"({"robot": {"mass": Infinity}})"), {400, nullptr});
    check_error(post("/api/runs", R"({"robot": {"mass": 1e999}})"), {400, nullptr});
    check_error(post("/api/simulate", R"({"weights": [1e999]})"), {400, nullptr});
  }
  SUBCASE("an unknown field") {
    check_error(post("/api/runs", R"({"bogus": 1})"), {400, "bogus"});
    check_error(post("/api/runs", R"({"robot": {"colour": "red"}})"), {400, "robot.colour"});
    // realtime_factor belongs to runs, not to simulate.
    json body = with_weights(17);
    body["realtime_factor"] = 1;
    check_error(post("/api/simulate", body.dump()), {400, "realtime_factor"});
  }
  SUBCASE("an unknown trajectory kind") {
    check_error(post("/api/runs", R"({"trajectory": {"kind": "spiral"}})"),
                {400, "trajectory.kind"});
    check_error(post("/api/simulate", R"({"trajectory": {"kind": "spiral"}, "torques": [[0, 0]]})"),
                {400, "trajectory.kind"});
  }
  SUBCASE("weight lists of another length") {
    check_error(post("/api/simulate", with_weights(16).dump()), {400, "weights"});
    check_error(post("/api/simulate", with_weights(18).dump()), {400, "weights"});
    check_error(post("/api/runs", R"({"pso": {"lower": [1, 2]}})"), {400, "pso.lower"});
  }
  SUBCASE("more torques than samples") {
    // 0.8 s at Ts 0.4 is two samples.
    check_error(post("/api/simulate",
                     R"({"trajectory": {"duration": 0.8}, "torques": [[0, 0], [0, 0], [0, 0]]})"),
                {400, "torques"});
  }
  SUBCASE("a tuning job over the work cap") {
    check_error(post("/api/runs", R"({"pso": {"particles": 1000, "iterations": 10000}})"),
                {400, "pso.iterations"});
  }
  SUBCASE("a bad Last-Event-ID") {
    const std::string id = start_run(*client, online_small());
    auto result = client->Get(("/api/runs/" + id + "/events").c_str(),
                              httplib::Headers{{"Last-Event-ID", "abc"}});
    check_error(result, {400, "Last-Event-ID"});
  }
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a 400 names every invalid field at once, the first as error and field") {
  ServerProcess server;
  auto client = server.client();
  // Two out of range, one of the wrong type, one unknown, one inverted box bound.
  const auto result = client->Post(
      "/api/runs",
      R"({"robot": {"mass": -5, "inertia": "abc"}, "pso": {"particles": 0, "lower": [5, -3, -3, -3, -3, -3, -3, -3, -3, -3, -3, -3, -3, -3, -3, 0, 0]}, "colour": 1})",
      "application/json");
  REQUIRE(result);
  CHECK(result->status == 400);
  const json doc = body_json(result);
  REQUIRE(doc["errors"].is_array());
  std::vector<std::string> fields;
  for (const json& e : doc["errors"]) {
    CHECK(e["message"].is_string());
    fields.push_back(e["field"].get<std::string>());
  }
  // Read errors (type, unknown key) come first, by key; then the rules, in declaration order.
  CHECK(fields == std::vector<std::string>{"colour", "robot.inertia", "robot.mass", "pso.particles", "pso.upper[0]"});
  CHECK(doc["field"] == "colour");
  CHECK(doc["error"] == doc["errors"][0]["message"]);
  const std::string box = doc["errors"][4]["message"].get<std::string>();
  CAPTURE(box);
  CHECK(box.find("v11") == 0);  // named as the form's row, not only by its path
  CHECK(box.find("pso.upper[0]") != std::string::npos);

  // A study names them under base.
  const auto study = client->Post(
      "/api/studies", R"({"base": {"robot": {"mass": -5}, "pso": {"particles": 0}, "weights": [0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0]}})",
      "application/json");
  REQUIRE(study);
  CHECK(study->status == 400);
  const json sdoc = body_json(study);
  REQUIRE(sdoc["errors"].size() == 2);
  CHECK(sdoc["errors"][0]["field"] == "base.robot.mass");
  CHECK(sdoc["errors"][1]["field"] == "base.pso.particles");
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a body over 1 MiB is 413") {
  ServerProcess server;
  auto client = server.client();
  // Just under the limit is read (and rejected for its content); just over is 413.
  const std::size_t limit = 1 << 20;
  const std::string prefix = R"({"bogus": ")";
  const std::string suffix = R"("})";
  const std::string under = prefix + std::string(limit - prefix.size() - suffix.size(), 'a') + suffix;
  REQUIRE(under.size() == limit);
  check_error(client->Post("/api/runs", under, "application/json"), {400, "bogus"});
  const std::string over = prefix + std::string(limit, 'a') + suffix;
  check_error(client->Post("/api/runs", over, "application/json"), {413, nullptr});
  check_error(client->Post("/api/simulate", over, "application/json"), {413, nullptr});
  // The server is still fine.
  auto health = client->Get("/api/health");
  REQUIRE(health);
  CHECK(health->status == 200);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("unknown runs and API paths are 404") {
  ServerProcess server;
  auto client = server.client();
  for (const char* path : {"/api/runs/999", "/api/runs/999/result", "/api/runs/999/result.csv",
                           "/api/runs/999/events", "/api/runs/abc", "/api/runs/01",
                           "/api/nope", "/api", "/api/runs/1/nope", "/api/health/x"}) {
    CAPTURE(path);
    check_error(client->Get(path), {404, nullptr});
  }
  check_error(client->Delete("/api/runs/999"), {404, nullptr});
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a wrong method is 405 with an Allow header") {
  ServerProcess server;
  auto client = server.client();
  struct Case {
    httplib::Result result;
    std::string allow;
  };
  std::vector<Case> cases;
  cases.push_back({client->Delete("/api/health"), "GET"});
  cases.push_back({client->Post("/api/config", "{}", "application/json"), "GET"});
  cases.push_back({client->Get("/api/simulate"), "POST"});
  cases.push_back({client->Put("/api/runs", "{}", "application/json"), "GET, POST"});
  cases.push_back({client->Patch("/api/runs/1", "{}", "application/json"), "GET, DELETE"});
  cases.push_back({client->Post("/api/runs/1/result", "{}", "application/json"), "GET"});
  cases.push_back({client->Delete("/api/runs/1/events"), "GET"});
  for (auto& c : cases) {
    CAPTURE(c.allow);
    check_error(c.result, {405, nullptr});
    CHECK(c.result->get_header_value("Allow") == c.allow);
  }
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a request without Content-Length is answered at once: 405 for a wrong method, else 411") {
  ServerProcess server;
  for (const char* method : {"PUT", "PATCH", "POST"}) {
    CAPTURE(method);
    const std::string response = raw_exchange(
        server.port(), std::string(method) + " /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
    CHECK(response.rfind("HTTP/1.1 405", 0) == 0);
    CHECK(response.find("Allow: GET\r\n") != std::string::npos);
  }
  const std::string post = raw_exchange(
      server.port(), "POST /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  CHECK(post.rfind("HTTP/1.1 411", 0) == 0);
  CHECK(post.find("needs a Content-Length header") != std::string::npos);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a finished run cannot be cancelled and has no result until done") {
  ServerProcess server;
  auto client = server.client();
  json paced = long_paced();
  const std::string id = start_run(*client, paced);
  REQUIRE(wait_for_status(*client, id, {"running"}) == "running");
  auto early = client->Get(("/api/runs/" + id + "/result").c_str());
  check_error(early, {409, nullptr});
  CHECK(body_json(early)["status"] == "running");
  check_error(client->Get(("/api/runs/" + id + "/result.csv").c_str()), {409, nullptr});

  REQUIRE(client->Delete(("/api/runs/" + id).c_str()));
  auto again = client->Delete(("/api/runs/" + id).c_str());
  check_error(again, {409, nullptr});
  CHECK(body_json(again)["status"] == "cancelled");
  // A cancelled run keeps no result.
  check_error(client->Get(("/api/runs/" + id + "/result").c_str()), {409, nullptr});

  const std::string quick = start_run(*client, online_small());
  REQUIRE(wait_for_status(*client, quick, {"done"}) == "done");
  check_error(client->Delete(("/api/runs/" + quick).c_str()), {409, nullptr});
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("the queue is capped: 503 beyond --max-queued") {
  ServerProcess server({"--max-runs", "1", "--max-queued", "1"});
  auto client = server.client();
  const std::string running = start_run(*client, long_busy());
  REQUIRE(wait_for_status(*client, running, {"running"}) == "running");
  const std::string queued = start_run(*client, long_busy());
  CHECK(wait_for_status(*client, queued, {"queued"}) == "queued");
  check_error(client->Post("/api/runs", long_busy().dump(), "application/json"), {503, nullptr});
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("JSON bodies are read up to the limit, other types (form-encoded included) are 415") {
  ServerProcess server;
  auto client = server.client();
  // 300 torque pairs padded with JSON whitespace to 500 KB.
  json body = {{"sample_time", 0.1}, {"trajectory", {{"duration", 30.0}}}, {"torques", json::array()}};
  for (int k = 0; k < 300; ++k) body["torques"].push_back({0.0123456789, -0.0123456789});
  std::string text = body.dump();
  text += std::string(500 * 1000 - text.size(), ' ');
  for (const char* type : {"application/json", "application/json; charset=utf-8", "application/merge-patch+json"}) {
    CAPTURE(type);
    auto res = client->Post("/api/simulate", text, type);
    REQUIRE(res);
    CHECK(res->status == 200);
    CHECK(body_json(res)["samples"]["t"].size() == 300);
  }
  // Beyond the limit, whatever the type: 413 stating the real limit.
  const std::string over(1048577, ' ');
  for (const char* type : {"application/x-www-form-urlencoded", "application/json"}) {
    CAPTURE(type);
    auto res = client->Post("/api/runs", over, type);
    check_error(res, {413, nullptr});
    CHECK(body_json(res)["error"] == "request body too large (the limit is 1048576 bytes)");
  }
  // Not JSON: 415 naming the header. Form-encoded, text/plain and multipart bodies are what a
  // page on another site can send without a preflight (issue 29): never read as JSON.
  for (const char* type : {"application/x-www-form-urlencoded", "text/plain", "multipart/form-data; boundary=x",
                           "application/xml"}) {
    CAPTURE(type);
    auto res = client->Post("/api/runs", "{}", type);
    check_error(res, {415, "Content-Type"});
    CHECK(body_json(res)["error"].get<std::string>().find(std::string("Content-Type ") + type) == 0);
  }
  CHECK(client->Get("/api/health")->status == 200);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("unknown query parameters are 400s naming the parameter, as unknown body fields are") {
  ServerProcess server;
  auto client = server.client();
  auto res = client->Get("/api/runs?limit=5&colour=red");
  check_error(res, {400, "colour"});
  CHECK(body_json(res)["error"] ==
        "unknown query parameter colour (known here: before, group, label, limit)");
  res = client->Get("/api/health?verbose=1");
  check_error(res, {400, "verbose"});
  CHECK(body_json(res)["error"] == "unknown query parameter verbose (this endpoint takes none)");
  check_error(client->Post("/api/runs?dry_run=1", "{}", "application/json"), {400, "dry_run"});
  check_error(client->Get("/api/config?kind=ramsete&x=1"), {400, "x"});
  check_error(client->Get("/api/runs/1?wait=1&timeout=3"), {400, "timeout"});
  CHECK(client->Get("/api/config?kind=ramsete")->status == 200);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("the edges: pso.seed up to 2^53 exactly, ranges in messages, known fields, one wording") {
  ServerProcess server;
  auto client = server.client();
  auto post = [&](const std::string& path, const std::string& body) {
    return client->Post(path, body, "application/json");
  };
  const std::string range = "pso.seed must be an integer in [0, 9007199254740992], got ";
  for (const char* seed : {"9007199254740993", "18446744073709551615", "-1", "1e300"}) {
    CAPTURE(seed);
    auto res = post("/api/runs", std::string(R"({"pso": {"seed": )") + seed + "}}");
    check_error(res, {400, "pso.seed"});
    CHECK(body_json(res)["error"].get<std::string>().rfind(range, 0) == 0);
  }
  json top = offline_small();
  top["pso"]["seed"] = 9007199254740992ULL;
  auto accepted = post("/api/runs", top.dump());
  REQUIRE(accepted);
  CHECK(accepted->status == 201);

  // The lists of known fields name the fields the endpoint takes beside the configuration.
  auto unknown = post("/api/simulate", R"({"colour": 1})");
  check_error(unknown, {400, "colour"});
  const std::string simulate = body_json(unknown)["error"];
  CHECK(simulate.find("torques") != std::string::npos);
  CHECK(simulate.find("weights") != std::string::npos);
  const std::string runs = body_json(post("/api/runs", R"({"colour": 1})"))["error"];
  CHECK(runs.find("label") != std::string::npos);
  CHECK(runs.find("realtime_factor") != std::string::npos);
  const std::string studies = body_json(post("/api/studies", R"({"colour": 1})"))["error"];
  CHECK(studies.find("tune, run)") != std::string::npos);

  // A study's base without weights: the field and what it needs, with one prefix.
  auto base = post("/api/studies", R"({"base": {"trajectory": {"duration": 2}}, "trials": 2})");
  check_error(base, {400, "base.weights"});
  CHECK(body_json(base)["error"] ==
        "base.weights is missing: a study of controller.kind cdnc needs its 17 weights (or \"tune\": true)");

  // One wording for runs and studies.
  auto run = client->Get("/api/runs/42");
  auto study = client->Get("/api/studies/42");
  check_error(run, {404, nullptr});
  check_error(study, {404, nullptr});
  CHECK(body_json(run)["error"] == "no run with id \"42\" (unknown, or dropped)");
  CHECK(body_json(study)["error"] == "no study with id \"42\" (unknown, or dropped)");
  auto source = post("/api/studies", R"({"run": "42", "trials": 2})");
  check_error(source, {400, "run"});
  CHECK(body_json(source)["error"] == "no run with id \"42\" (unknown, or dropped)");
  CHECK(server.stop(SIGTERM, 2s));
}
