// Every endpoint's happy path: health, config, simulate, runs and their results, static files.
#include <doctest/doctest.h>

#include <filesystem>
#include <sstream>
#include <thread>

#include "server_process.hpp"

using namespace endpoint;

namespace {

const std::vector<std::string> kColumns = {
    "t",         "x",        "y",        "theta",     "v",     "omega",
    "wheel_right", "wheel_left", "tau_right", "tau_left", "x_ref", "y_ref",
    "theta_ref", "e_x",      "e_y",      "e_theta",   "cost"};

void check_columns(const json& samples, std::size_t rows) {
  REQUIRE(samples.is_object());
  CHECK(samples.size() == kColumns.size());
  for (const auto& column : kColumns) {
    CAPTURE(column);
    REQUIRE(samples.contains(column));
    CHECK(samples[column].size() == rows);
  }
}

}  // namespace

TEST_CASE("GET /api/health answers ok with the version") {
  ServerProcess server;
  auto client = server.client();
  auto result = client->Get("/api/health");
  REQUIRE(result);
  CHECK(result->status == 200);
  CHECK(result->get_header_value("Content-Type") == "application/json");
  CHECK(body_json(result) == json{{"status", "ok"}, {"version", "0.1.0"}});
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("GET /api/config returns the default configuration with every field") {
  ServerProcess server;
  auto client = server.client();
  auto result = client->Get("/api/config");
  REQUIRE(result);
  CHECK(result->status == 200);
  const json config = body_json(result);
  CHECK(config["robot"]["wheel_radius"] == 0.075);
  CHECK(config["robot"]["track_width"] == 0.39);
  CHECK(config["robot"]["mass"] == 10.0);
  CHECK(config["sample_time"] == 0.4);
  CHECK(config["substeps"] == 10);
  CHECK(config["trajectory"]["kind"] == "paper");
  CHECK(config["trajectory"]["duration"] == 120.0);
  CHECK(config["pso"]["particles"] == 20);
  CHECK(config["pso"]["iterations"] == 25);
  CHECK(config["pso"]["lower"].size() == 17);
  CHECK(config["tuning"]["mode"] == "online");
  CHECK(config["tuning"]["cost_weights"].size() == 5);
  for (const char* key : {"robot", "trajectory", "sample_time", "substeps", "initial_pose",
                          "disturbance", "controller", "pso", "tuning"}) {
    CAPTURE(key);
    CHECK(config.contains(key));
  }
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("POST /api/simulate takes one of the --max-runs worker slots, as a run does") {
  ServerProcess server({"--max-runs", "1"});
  auto client = server.client();
  const json body = {{"controller", {{"kind", "kanayama"}}}, {"trajectory", {{"duration", 2.0}}}};
  auto free = client->Post("/api/simulate", body.dump(), "application/json");
  REQUIRE(free);
  CHECK(free->status == 200);
  // The one worker runs a job: no slot for a simulation, a 503 the client may retry.
  const std::string busy = start_run(*client, long_busy());
  REQUIRE(wait_for_status(*client, busy, {"running"}) == "running");
  auto refused = client->Post("/api/simulate", body.dump(), "application/json");
  REQUIRE(refused);
  CHECK(refused->status == 503);
  CHECK(refused->has_header("Retry-After"));
  CHECK(body_json(refused)["error"].get<std::string>().find("--max-runs 1") != std::string::npos);
  REQUIRE(client->Delete("/api/runs/" + busy));
  // The slot comes back once the worker has stopped the run (at the core's next check).
  int status = 0;
  for (const auto until = Clock::now() + 10s; Clock::now() < until && status != 200;) {
    auto again = client->Post("/api/simulate", body.dump(), "application/json");
    REQUIRE(again);
    status = again->status;
    if (status != 200) std::this_thread::sleep_for(50ms);
  }
  CHECK(status == 200);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("POST /api/simulate has a deadline (--simulate-timeout): a 503 naming it, the slot given back") {
  ServerProcess server({"--max-runs", "1", "--simulate-timeout", "0.5"});
  auto client = server.client();
  // Some seconds of MPC solves (20,000 samples), well inside the work cap.
  const json slow = {{"controller", {{"kind", "mpc"}}}, {"trajectory", {{"duration", 2000.0}}}};
  const auto start = Clock::now();
  auto stopped = client->Post("/api/simulate", slow.dump(), "application/json");
  const auto took = Clock::now() - start;
  REQUIRE(stopped);
  CHECK(stopped->status == 503);
  CHECK_FALSE(stopped->has_header("Retry-After"));  // the same request would time out again
  const std::string error = body_json(stopped)["error"].get<std::string>();
  CHECK(error.find("--simulate-timeout 0.5 s") != std::string::npos);
  CHECK(error.find("cdnc simulate") != std::string::npos);
  CHECK(took < 10s);
  // The worker slot is free again at once: a short simulation is answered.
  const json quick = {{"controller", {{"kind", "kanayama"}}}, {"trajectory", {{"duration", 2.0}}}};
  auto next = client->Post("/api/simulate", quick.dump(), "application/json");
  REQUIRE(next);
  CHECK(next->status == 200);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("POST /api/simulate runs closed and open loop") {
  ServerProcess server;
  auto client = server.client();

  SUBCASE("closed loop with 17 weights") {
    json body = {{"trajectory", {{"duration", 2.0}}}, {"sample_time", 0.1}};
    body["weights"] = json::array();
    for (int i = 0; i < 17; ++i) body["weights"].push_back(i < 15 ? 0.5 : 0.3);
    auto result = client->Post("/api/simulate", body.dump(), "application/json");
    REQUIRE(result);
    REQUIRE_MESSAGE(result->status == 200, result->body);
    const json doc = body_json(result);
    check_columns(doc["samples"], 20);
    CHECK(doc["mse"].is_number());
    CHECK(doc["samples"]["t"][1] == doctest::Approx(0.1));
  }
  SUBCASE("open loop with torques, one a sample") {
    const json body = {{"trajectory", {{"duration", 2.0}}},
                       {"sample_time", 0.1},
                       {"torques", {{0.1, 0.1}, {0.2, -0.2}, {0.0, 0.0}}}};
    auto result = client->Post("/api/simulate", body.dump(), "application/json");
    REQUIRE(result);
    REQUIRE_MESSAGE(result->status == 200, result->body);
    const json doc = body_json(result);
    check_columns(doc["samples"], 3);
    CHECK(doc["samples"]["tau_right"][1] == doctest::Approx(0.2));
    CHECK(doc["samples"]["tau_left"][1] == doctest::Approx(-0.2));
    CHECK(doc["mse"].is_number());
  }
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a run goes from POST /api/runs to its result, CSV and detail") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, offline_small());
  REQUIRE(wait_for_status(*client, id, {"done", "failed", "cancelled"}) == "done");

  SUBCASE("GET /api/runs/{id}") {
    const json run = body_json(client->Get("/api/runs/" + id));
    CHECK(run["id"] == id);
    CHECK(run["status"] == "done");
    CHECK(run["progress"] == 1.0);
    CHECK(run["mse"].is_number());
    CHECK(run["weights"].size() == 17);
    CHECK(run["config"]["pso"]["particles"] == 4);
    CHECK(run["config"]["tuning"]["mode"] == "offline");
    CHECK(run["created"].is_string());
    CHECK_FALSE(run.contains("error"));
  }
  SUBCASE("GET /api/runs/{id}/result is the document cdnc tune prints") {
    auto result = client->Get("/api/runs/" + id + "/result");
    REQUIRE(result);
    CHECK(result->status == 200);
    const json doc = body_json(result);
    check_columns(doc["samples"], 20);
    CHECK(doc["iterations"]["iteration"] == json{1, 2, 3});
    CHECK(doc["iterations"]["best_mse"].size() == 3);
    CHECK(doc["weights"].size() == 17);
    CHECK(doc["outcome"] == "completed");
    const json run = body_json(client->Get("/api/runs/" + id));
    CHECK(doc["mse"] == run["mse"]);
  }
  SUBCASE("GET /api/runs/{id}/result.csv has a header and one row a sample") {
    auto result = client->Get("/api/runs/" + id + "/result.csv");
    REQUIRE(result);
    CHECK(result->status == 200);
    CHECK(result->get_header_value("Content-Type").rfind("text/csv", 0) == 0);
    std::istringstream lines(result->body);
    std::string header;
    std::getline(lines, header);
    std::string expected;
    for (const auto& column : kColumns) expected += (expected.empty() ? "" : ",") + column;
    CHECK(header == expected);
    int rows = 0;
    for (std::string line; std::getline(lines, line);) {
      if (!line.empty()) ++rows;
    }
    CHECK(rows == 20);
  }
  SUBCASE("GET /api/runs lists it") {
    const json list = body_json(client->Get("/api/runs"));
    REQUIRE(list["runs"].size() == 1);
    const json& entry = list["runs"][0];
    CHECK(entry["id"] == id);
    CHECK(entry["status"] == "done");
    CHECK(entry["progress"] == 1.0);
    CHECK(entry["mse"].is_number());
    CHECK(entry["created"].is_string());
  }
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("an online run reports its samples and no iterations") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, online_small());
  REQUIRE(wait_for_status(*client, id, {"done", "failed", "cancelled"}) == "done");
  const json doc = body_json(client->Get("/api/runs/" + id + "/result"));
  check_columns(doc["samples"], 10);
  CHECK(doc["outcome"] == "completed");
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("an empty POST /api/runs body starts a run with the defaults") {
  ServerProcess server;
  auto client = server.client();
  auto result = client->Post("/api/runs", "", "application/json");
  REQUIRE(result);
  CHECK(result->status == 201);
  const json doc = body_json(result);
  CHECK((doc["status"] == "queued" || doc["status"] == "running"));
  const json run = body_json(client->Get("/api/runs/" + doc["id"].get<std::string>()));
  CHECK(run["config"]["pso"]["particles"] == 20);
  CHECK(run["realtime_factor"] == 0.0);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("runs are listed newest first and finished runs are capped, oldest dropped first") {
  ServerProcess server({"--max-finished", "2"});
  auto client = server.client();
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i) {
    ids.push_back(start_run(*client, online_small()));
    REQUIRE(wait_for_status(*client, ids.back(), {"done"}) == "done");
  }
  const json list = body_json(client->Get("/api/runs"));
  REQUIRE(list["runs"].size() == 2);
  CHECK(list["runs"][0]["id"] == ids[2]);
  CHECK(list["runs"][1]["id"] == ids[1]);
  auto dropped = client->Get("/api/runs/" + ids[0]);
  REQUIRE(dropped);
  CHECK(dropped->status == 404);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("static files come from the web root and nothing outside it can be read") {
  ServerProcess server;
  auto client = server.client();
  auto index = client->Get("/");
  REQUIRE(index);
  CHECK(index->status == 200);
  CHECK(index->get_header_value("Content-Type").rfind("text/html", 0) == 0);
  CHECK(index->body.find("endpoint test page") != std::string::npos);

  auto script = client->Get("/js/app.js");
  REQUIRE(script);
  CHECK(script->status == 200);
  CHECK(script->get_header_value("Content-Type").find("javascript") != std::string::npos);

  auto missing = client->Get("/missing.html");
  REQUIRE(missing);
  CHECK(missing->status == 404);

  for (const char* path : {"/../secret.txt", "/%2e%2e/secret.txt", "/js/../../secret.txt",
                           "/..%2fsecret.txt", "/js/%2e%2e/%2e%2e/secret.txt"}) {
    CAPTURE(path);
    auto escape = client->Get(path);
    if (escape) {
      CHECK(escape->status != 200);
      CHECK(escape->body.find("TOP SECRET") == std::string::npos);
    }
  }
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a web root without index.html gets a placeholder page at /") {
  ServerProcess probe;  // only for a fresh directory
  const std::string empty = probe.dir() + "/empty";
  std::filesystem::create_directories(empty);
  ServerProcess server({"--web-root", empty});
  auto result = server.client()->Get("/");
  REQUIRE(result);
  CHECK(result->status == 200);
  CHECK(result->body.find("cdnc-server") != std::string::npos);
  CHECK(server.stop(SIGTERM, 2s));
  CHECK(probe.stop(SIGTERM, 2s));
}

TEST_CASE("labels: POST /api/runs takes one, GET /api/runs?label= lists that set page by page") {
  ServerProcess server;
  auto client = server.client();
  std::vector<std::string> sweep;
  for (int seed = 1; seed <= 3; ++seed) {
    json body = online_small();
    body["pso"]["seed"] = seed;
    body["label"] = "sweep-a";
    sweep.push_back(start_run(*client, body));
    json other = online_small();
    other["label"] = "sweep-b";
    start_run(*client, other);
  }
  start_run(*client, online_small());  // no label
  const json all = body_json(client->Get("/api/runs?label=sweep-a"));
  REQUIRE(all["runs"].size() == 3);
  CHECK(all["next_before"].is_null());
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(all["runs"][i]["id"] == sweep[2 - i]);  // newest first
    CHECK(all["runs"][i]["label"] == "sweep-a");
  }
  const json first = body_json(client->Get("/api/runs?label=sweep-a&limit=2"));
  REQUIRE(first["runs"].size() == 2);
  REQUIRE(first["next_before"] == sweep[1]);
  const json rest = body_json(client->Get("/api/runs?label=sweep-a&limit=2&before=" + sweep[1]));
  REQUIRE(rest["runs"].size() == 1);
  CHECK(rest["runs"][0]["id"] == sweep[0]);
  CHECK(rest["next_before"].is_null());
  CHECK(body_json(client->Get("/api/runs?label=none-such"))["runs"].empty());
  CHECK(body_json(client->Get("/api/runs/" + sweep[0]))["label"] == "sweep-a");
  CHECK(body_json(client->Get("/api/runs?limit=1"))["runs"][0]["label"].is_null());

  for (const json& bad : {json(""), json(std::string(65, 'x')), json(5), json("tab\there")}) {
    CAPTURE(bad.dump());
    json body = online_small();
    body["label"] = bad;
    auto res = client->Post("/api/runs", body.dump(), "application/json");
    REQUIRE(res);
    CHECK(res->status == 400);
    CHECK(body_json(res)["field"] == "label");
    CHECK(body_json(res)["error"].get<std::string>().rfind(
              "label must be a string of 1 to 64 bytes without control characters, got ", 0) == 0);
  }
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("GET /api/runs/{id}?wait=S answers when the run ends, or after S seconds") {
  ServerProcess server;
  auto client = server.client(70s);
  // A run that ends: the long poll answers with its final document.
  const std::string quick = start_run(*client, online_small());
  auto done = client->Get("/api/runs/" + quick + "?wait=30");
  REQUIRE(done);
  CHECK(done->status == 200);
  CHECK(body_json(done)["status"] == "done");

  // A run that does not end within the wait: the document as it is then.
  const std::string paced = start_run(*client, long_paced());
  const auto start = Clock::now();
  auto still = client->Get("/api/runs/" + paced + "?wait=1");
  const auto waited = Clock::now() - start;
  REQUIRE(still);
  CHECK(still->status == 200);
  CHECK(body_json(still)["status"] != "done");
  CHECK(waited >= 900ms);

  // A cancel wakes a waiting poll at once.
  std::thread canceller([&] {
    std::this_thread::sleep_for(300ms);
    server.client()->Delete("/api/runs/" + paced);
  });
  const auto before_cancel = Clock::now();
  auto cancelled = client->Get("/api/runs/" + paced + "?wait=60");
  canceller.join();
  REQUIRE(cancelled);
  CHECK(body_json(cancelled)["status"] == "cancelled");
  CHECK(Clock::now() - before_cancel < 30s);

  auto bad = client->Get("/api/runs/" + quick + "?wait=61");
  REQUIRE(bad);
  CHECK(bad->status == 400);
  CHECK(body_json(bad)["field"] == "wait");
  CHECK(body_json(bad)["error"] == "wait must be an integer in [0, 60], got \"61\"");
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("GET /api/runs/{id}/events?only=status streams the status and done events alone") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, online_small());
  const SseStream all = read_events(server.port(), id);
  const SseStream status = read_events(server.port(), id, {}, SIZE_MAX, "?only=status");
  REQUIRE(all.saw_done);
  REQUIRE(status.saw_done);
  std::vector<SseEvent> expected;
  for (const auto& e : all.events) {
    if (e.event == "status" || e.event == "done") expected.push_back(e);
  }
  REQUIRE(status.events.size() == expected.size());
  REQUIRE(expected.size() < all.events.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    CHECK(status.events[i].id == expected[i].id);  // the ids of the whole stream
    CHECK(status.events[i].raw == expected[i].raw);
  }
  // Resuming the filtered stream after its first event gives the rest.
  const SseStream resumed = read_events(server.port(), id, {{"Last-Event-ID", std::to_string(expected[0].id)}},
                                        SIZE_MAX, "?only=status");
  CHECK(resumed.events.size() == expected.size() - 1);
  auto bad = client->Get("/api/runs/" + id + "/events?only=samples");
  REQUIRE(bad);
  CHECK(bad->status == 400);
  CHECK(body_json(bad)["field"] == "only");
  CHECK(server.stop(SIGTERM, 2s));
}
