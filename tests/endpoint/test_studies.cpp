// /api/studies: submit (with base or "run": ID), list, detail with the summary, trial lines,
// paths, the event stream with Last-Event-ID, cancel, and bad documents naming the field.
#include <doctest/doctest.h>

#include <sstream>

#include "server_process.hpp"

using namespace endpoint;

namespace {

json small_study(int trials) {
  return {{"base", {{"controller", {{"kind", "kanayama"}}}, {"trajectory", {{"duration", 12.0}}}}},
          {"trials", trials},
          {"seed", 4},
          {"variations", json::array({{{"field", "robot.mass"}, {"uniform", {7, 13}}},
                                      {{"field", "robot.inertia"}, {"normal", {0.34, 0.1}}},
                                      {{"field", "initial_pose.theta"}, {"choice", {-0.5, 0.5}}}})},
          {"failure", {{"rms_position", 0.02}}}};
}

std::string start_study(httplib::Client& client, const json& body) {
  auto result = client.Post("/api/studies", body.dump(), "application/json");
  REQUIRE(result);
  REQUIRE_MESSAGE(result->status == 201, result->body);
  const json doc = body_json(result);
  CHECK(result->get_header_value("Location") == "/api/studies/" + doc["id"].get<std::string>());
  return doc["id"].get<std::string>();
}

json wait_until_final(httplib::Client& client, const std::string& id) {
  const auto deadline = Clock::now() + 30s;
  json doc;
  while (Clock::now() < deadline) {
    doc = body_json(client.Get("/api/studies/" + id));
    const std::string status = doc.value("status", "");
    if (status == "done" || status == "cancelled" || status == "failed") return doc;
    std::this_thread::sleep_for(50ms);
  }
  FAIL("study " << id << " did not finish: " << doc.dump());
  return doc;
}

struct Event {
  std::uint64_t id = 0;
  std::string type;
  json data;
};

std::vector<Event> read_study_events(int port, const std::string& id, const httplib::Headers& headers = {}) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(20s);
  std::vector<Event> events;
  std::string buffer;
  client.Get("/api/studies/" + id + "/events", headers, [&](const char* data, std::size_t length) {
    buffer.append(data, length);
    for (std::size_t end; (end = buffer.find("\n\n")) != std::string::npos;) {
      std::istringstream block(buffer.substr(0, end));
      buffer.erase(0, end + 2);
      Event event;
      for (std::string line; std::getline(block, line);) {
        if (line.rfind("id: ", 0) == 0) event.id = std::stoull(line.substr(4));
        if (line.rfind("event: ", 0) == 0) event.type = line.substr(7);
        if (line.rfind("data: ", 0) == 0) event.data = json::parse(line.substr(6));
      }
      if (!event.type.empty()) events.push_back(event);
    }
    return true;
  });
  return events;
}

void check_400(const httplib::Result& result, const std::string& field, const std::string& message) {
  REQUIRE(result);
  CHECK(result->status == 400);
  const json doc = body_json(result);
  CAPTURE(doc.dump());
  CHECK(doc["field"] == field);
  CHECK(doc["error"].get<std::string>().find(message) != std::string::npos);
}

}  // namespace

TEST_CASE("a study runs to done: summary, trial lines in order, paths of the first 100 trials") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_study(*client, small_study(130));
  const json done = wait_until_final(*client, id);
  CHECK(done["status"] == "done");
  CHECK(done["trials"] == 130);
  CHECK(done["completed"] == 130);
  CHECK(done["progress"] == 1.0);
  CHECK(done["fields"] == json::array({"robot.mass", "robot.inertia", "initial_pose.theta"}));
  CHECK(done["failure"]["rms_position"] == 0.02);
  const json summary = done["summary"];
  REQUIRE(summary.is_object());
  CHECK(summary["trials"] == 130);
  CHECK(summary["failed"] == done["failed"]);
  CHECK(summary["metrics"]["mse"]["count"] == 130);
  CHECK(summary["sensitivity"]["robot.inertia"]["mse"].is_number());

  auto lines = client->Get("/api/studies/" + id + "/trials");
  REQUIRE(lines);
  CHECK(lines->status == 200);
  CHECK(lines->get_header_value("Content-Type") == "application/x-ndjson");
  std::istringstream text(lines->body);
  int expected = 0, failed = 0;
  for (std::string line; std::getline(text, line); ++expected) {
    const json trial = json::parse(line);
    CHECK(trial["trial"] == expected);
    CHECK(!trial.contains("path"));
    failed += trial["failed"].get<bool>() ? 1 : 0;
  }
  CHECK(expected == 130);
  CHECK(failed == done["failed"]);
  CHECK(failed > 0);

  const json paths = body_json(client->Get("/api/studies/" + id + "/paths"))["paths"];
  REQUIRE(paths.size() == 100);
  CHECK(paths[0]["trial"] == 0);
  CHECK(paths[99]["trial"] == 99);
  CHECK(paths[5]["path"].size() <= 150);
  CHECK(paths[5]["path"][0] == json::array({0.2, 0.0}));  // the start pose

  const json list = body_json(client->Get("/api/studies"))["studies"];
  REQUIRE(list.size() == 1);
  CHECK(list[0]["id"] == id);
  CHECK(list[0]["status"] == "done");
}

TEST_CASE("study events: a trial event per trial (with its path for the first 100), status, done last") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_study(*client, small_study(110));
  const auto events = read_study_events(server.port(), id);
  REQUIRE(!events.empty());
  CHECK(events.back().type == "done");
  CHECK(events.back().data["status"] == "done");
  CHECK(events.back().data["completed"] == 110);
  int trials = 0;
  std::uint64_t previous = 0;
  for (const Event& e : events) {
    CHECK(e.id == previous + 1);
    previous = e.id;
    if (e.type != "trial") continue;
    CHECK(e.data["trial"] == trials);
    CHECK(e.data.contains("path") == (trials < 100));
    ++trials;
  }
  CHECK(trials == 110);
  // Last-Event-ID resumes after that event, losing nothing.
  const std::uint64_t from = events.size() / 2;
  const auto rest = read_study_events(server.port(), id, {{"Last-Event-ID", std::to_string(from)}});
  REQUIRE(rest.size() == events.size() - from);
  CHECK(rest.front().id == from + 1);
  CHECK(rest.back().type == "done");
  auto bad = client->Get("/api/studies/" + id + "/events", {{"Last-Event-ID", "x"}});
  REQUIRE(bad);
  CHECK(bad->status == 400);
}

TEST_CASE("a study can take a finished run's configuration and weights") {
  ServerProcess server;
  auto client = server.client();
  json tuned = offline_small();
  tuned["controller"]["kind"] = "kanayama";
  const std::string run = start_run(*client, tuned);
  // Not finished yet, or finished: either answer names `run` or succeeds once done.
  wait_for_status(*client, run, {"done"});
  const json run_doc = body_json(client->Get("/api/runs/" + run));
  json body = small_study(5);
  body.erase("base");
  body["run"] = run;
  const std::string id = start_study(*client, body);
  const json done = wait_until_final(*client, id);
  CHECK(done["status"] == "done");
  CHECK(done["run"] == run);
  CHECK(done["weights"] == run_doc["weights"]);
  CHECK(done["base"]["trajectory"]["duration"] == 2.0);
  CHECK(done["kind"] == "kanayama");

  body["base"] = small_study(5)["base"];
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "run", "either base or run");
  body.erase("base");
  body["run"] = "999";
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "run", "run 999 does not exist");
}

TEST_CASE("bad study documents are 400s naming the field, and start nothing") {
  ServerProcess server;
  auto client = server.client();
  json body = small_study(5);
  body["variations"][2]["field"] = "robot.colour";
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "variations[2].field",
            "variations[2].field must be one of robot.mass");
  body = small_study(0);
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "trials",
            "trials must be between 1 and 100000, got 0");
  body = small_study(5);
  body["failure"] = {{"speed", 1}};
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "failure.speed", "not a metric");
  body = small_study(5);
  body["base"]["weights"] = {1, 2};
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "base.weights",
            "base.weights must have 5 values");
  CHECK(body_json(client->Get("/api/studies"))["studies"].empty());
  auto missing = client->Get("/api/studies/42");
  REQUIRE(missing);
  CHECK(missing->status == 404);
}

TEST_CASE("DELETE cancels a running study, and a second DELETE is a 409") {
  ServerProcess server;
  auto client = server.client();
  json body = small_study(100000);
  body["base"]["trajectory"]["duration"] = 120.0;
  const std::string id = start_study(*client, body);
  // Wait for some trials, then cancel.
  const auto deadline = Clock::now() + 20s;
  while (Clock::now() < deadline && body_json(client->Get("/api/studies/" + id))["completed"] == 0) {
    std::this_thread::sleep_for(20ms);
  }
  auto cancelled = client->Delete("/api/studies/" + id);
  REQUIRE(cancelled);
  CHECK(cancelled->status == 200);
  CHECK(body_json(cancelled)["status"] == "cancelled");
  const json doc = wait_until_final(*client, id);
  CHECK(doc["status"] == "cancelled");
  CHECK(doc["summary"].is_null());
  CHECK(doc["completed"].get<int>() < 100000);
  auto again = client->Delete("/api/studies/" + id);
  REQUIRE(again);
  CHECK(again->status == 409);
  const auto events = read_study_events(server.port(), id);
  REQUIRE(!events.empty());
  CHECK(events.back().type == "done");
  CHECK(events.back().data["status"] == "cancelled");
}

TEST_CASE("study event streams count against --max-streams like run streams") {
  ServerProcess server({"--max-streams", "1"});
  auto client = server.client();
  const std::string study = start_study(*client, small_study(3));
  // The one slot: a paced run's stream, held open on a raw socket.
  const std::string run = start_run(*client, long_paced());
  const int held = connect_raw(server.port());
  REQUIRE(held >= 0);
  REQUIRE(send_all(held, "GET /api/runs/" + run + "/events HTTP/1.1\r\nHost: x\r\n\r\n"));
  std::this_thread::sleep_for(300ms);  // the server has taken the slot
  auto refused = client->Get("/api/studies/" + study + "/events");
  REQUIRE(refused);
  CHECK(refused->status == 503);
  CHECK(refused->get_header_value("Retry-After") == "5");
  ::close(held);
  REQUIRE(client->Delete("/api/runs/" + run));
  // The slot is free again once the held stream has gone.
  std::this_thread::sleep_for(500ms);
  auto served = client->Get("/api/studies/" + study + "/events");
  REQUIRE(served);
  CHECK(served->status == 200);
  CHECK(server.stop(SIGTERM, 2s));
}
