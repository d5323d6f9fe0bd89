// Waypoint paths on the API (issue 19): POST /api/paths/preview (the reference and its
// warnings, no run), every 400 of the waypoint fields, the kind through simulate, runs (detail,
// result and done event with their warnings), compare and studies, and a 10 000-point body.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "server_process.hpp"

using namespace endpoint;

namespace {

const json kLane = {{"kind", "waypoints"},
                    {"points", {{0, 0}, {1, 0}, {1.5, 0.4}, {2, 0.8}, {3, 0.8}}},
                    {"speed", 0.25}};

//! A right angle in 2 s: the wheels cannot follow at the default max_wheel_speed.
const json kTooFast = {{"kind", "waypoints"}, {"points", {{0, 0}, {1, 0}, {1, 1}}}, {"times", {0, 1, 2}}};

httplib::Result post(httplib::Client& client, const std::string& path, const json& body) {
  return client.Post(path, body.dump(), "application/json");
}

void check_400(const httplib::Result& result, const std::string& field, const std::string& message) {
  REQUIRE(result);
  CHECK(result->status == 400);
  const json doc = body_json(result);
  CAPTURE(doc.dump());
  CHECK(doc["field"] == field);
  CHECK(doc["error"].get<std::string>().find(message) != std::string::npos);
}

bool has_wheel_warning(const json& warnings) {
  for (const json& w : warnings) {
    if (w["field"] == "trajectory" && w["message"].get<std::string>().find("robot.max_wheel_speed is 13.33") !=
                                           std::string::npos) {
      return true;
    }
  }
  return false;
}

json small_tuning(const json& trajectory) {
  return {{"trajectory", trajectory},
          {"controller", {{"kind", "kanayama"}}},
          {"pso", {{"particles", 3}, {"iterations", 2}}},
          {"tuning", {{"horizon", 3}, {"warmup_iterations", 3}}}};
}

}  // namespace

TEST_CASE("POST /api/paths/preview answers the reference columns and the warnings, no run") {
  ServerProcess server;
  auto client = server.client();
  auto res = post(*client, "/api/paths/preview", {{"trajectory", kLane}, {"sample_time", 0.5}});
  REQUIRE(res);
  REQUIRE(res->status == 200);
  const json doc = body_json(res);
  const double duration = (2 + 2 * std::hypot(0.5, 0.4)) / 0.25;  // the last knot
  CHECK(doc["duration"].get<double>() == doctest::Approx(duration));
  const int n = static_cast<int>(std::lround(duration / 0.5));
  for (const char* column : {"t", "x_ref", "y_ref", "theta_ref", "v_ref", "omega_ref", "wheel_right_ref",
                             "wheel_left_ref"}) {
    CAPTURE(column);
    CHECK(doc["samples"][column].size() == static_cast<std::size_t>(n));
  }
  CHECK(doc["samples"].size() == 8);
  CHECK(doc["samples"]["x_ref"][0] == 0.0);
  CHECK(doc["samples"]["t"][1] == 0.5);
  CHECK(doc["warnings"] == json::array());
  // The robot and the sample time shape the warnings; nothing was run.
  const json fast = body_json(post(*client, "/api/paths/preview", {{"trajectory", kTooFast}}));
  CHECK(has_wheel_warning(fast["warnings"]));
  // Back almost the way it came within one sample: a turn of 2.9 rad.
  const json hairpin = {{"kind", "waypoints"}, {"points", {{0, 0}, {1, 0}, {0, 0.2}}}, {"times", {0, 1, 2}}};
  const json coarse = body_json(post(*client, "/api/paths/preview",
                                     {{"trajectory", hairpin}, {"robot", {{"max_wheel_speed", 100}}}, {"sample_time", 1.0}}));
  REQUIRE(coarse["warnings"].size() == 1);
  CHECK(coarse["warnings"][0]["message"].get<std::string>().find("more than pi/2 in one sample") != std::string::npos);
  // The built-in kinds preview too (the dashboard draws any kind), with no warnings.
  const json paper = body_json(post(*client, "/api/paths/preview", json::object()));
  CHECK(paper["samples"]["x_ref"].size() == 300);
  CHECK(paper["warnings"] == json::array());
  CHECK(body_json(client->Get("/api/runs"))["runs"].empty());
}

TEST_CASE("every invalid waypoint field is a 400 naming it, and its index") {
  ServerProcess server;
  auto client = server.client();
  const auto with = [](json change) {
    json trajectory = kLane;
    trajectory.merge_patch(change);
    return json{{"trajectory", trajectory}};
  };
  struct Case {
    json body;
    std::string field, message;
  };
  const std::vector<Case> cases = {
      {{{"trajectory", {{"kind", "waypoints"}}}}, "trajectory.points", "must have 2 to 10000 points, got 0"},
      {with({{"points", {{0, 0}}}}), "trajectory.points", "must have 2 to 10000 points, got 1"},
      {with({{"points", {{0, 0}, {1, 0}, {1, 1}, {1, 1}}}}), "trajectory.points[3]",
       "trajectory.points[3] must be at least 1e-9 m from trajectory.points[2], got 0 m"},
      {with({{"points", {{0, 0}, {1, 0}, {1e7, 1}}}}), "trajectory.points[2]", "must be finite with |x| and |y| at most"},
      {with({{"points", {{0, 0}, {1, 0, 2}}}}), "trajectory.points[1]", "must be an array of 2 numbers"},
      {with({{"points", {{0, 0}, {1, "x"}}}}), "trajectory.points[1][1]", "must be a number"},
      {with({{"points", "here"}}), "trajectory.points", "must be an array of [x, y] pairs"},
      {with({{"times", {0, 1, 1, 3, 4}}}), "trajectory.times[2]", "must be greater than trajectory.times[1] (1), got 1"},
      {with({{"times", {0.5, 1, 2, 3, 4}}}), "trajectory.times[0]", "trajectory.times[0] must be 0, got 0.5"},
      {with({{"times", {0, 1, 2}}}), "trajectory.times", "must have 5 values (one per point), got 3"},
      {with({{"times", {0, 1, 2, 3, 2e6}}}), "trajectory.times[4]", "must be at most 1000000"},
      {with({{"speed", 0}}), "trajectory.speed", "must be greater than 0 and at most 1000, got 0"},
      {with({{"speed", "fast"}}), "trajectory.speed", "must be a number"},
      {with({{"interpolation", "bezier"}}), "trajectory.interpolation", "must be \"cubic\" or \"linear\", got \"bezier\""},
      {with({{"closed", "yes"}}), "trajectory.closed", "must be true or false"},
      {with({{"closed", true}, {"points", {{0, 0}, {1, 0}}}}), "trajectory.points",
       "must have 3 to 10000 points with trajectory.closed, got 2"},
      {with({{"closed", true}, {"points", {{0, 0}, {1, 0}, {1, 1}, {0, 0}}}}), "trajectory.points[3]",
       "a closed path returns to its first point by itself"},
      {with({{"radius", 2}}), "trajectory.radius", "trajectory.radius is not a field of trajectory.kind \"waypoints\""},
      {with({{"amplitude", 2}}), "trajectory.amplitude", "is not a field of trajectory.kind \"waypoints\""},
      {with({{"period", 20}}), "trajectory.period", "is not a field of trajectory.kind \"waypoints\""},
      {{{"trajectory", {{"kind", "circle"}, {"points", {{0, 0}, {1, 0}}}}}}, "trajectory.points",
       "trajectory.points is not a field of trajectory.kind \"circle\""},
      {{{"trajectory", {{"kind", "paper"}, {"speed", 1}}}}, "trajectory.speed", "is not a field of trajectory.kind \"paper\""},
      {{{"trajectory", {{"closed", true}}}}, "trajectory.closed", "is not a field of trajectory.kind \"paper\""},
      {{{"trajectory", {{"kind", "spline"}}}}, "trajectory.kind",
       "must be one of \"paper\", \"circle\", \"figure_eight\", \"waypoints\""},
      {with({{"duration", 0}}), "trajectory.duration", "must be greater than 0"},
      // The default duration, the last knot, is then 3.3e6 s.
      {with({{"speed", 1e-6}}), "trajectory.duration", "at most 1000000, got 3280624.8"},
      {with({{"speed", 5e-5}}), "trajectory.duration", "must give between 1 and 100000 samples, got 164031"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.body.dump());
    for (const char* route : {"/api/paths/preview", "/api/simulate", "/api/runs", "/api/compare"}) {
      CAPTURE(route);
      json body = c.body;
      if (std::string(route) == "/api/simulate") body["controller"] = {{"kind", "kanayama"}};
      check_400(post(*client, route, body), c.field, c.message);
    }
  }
  check_400(client->Get("/api/config?trajectory=spiral"), "trajectory", "must be one of");
  CHECK(body_json(client->Get("/api/runs"))["runs"].empty());  // nothing was queued
}

TEST_CASE("GET /api/config?trajectory=waypoints shows the kind's fields, a document that runs as it is") {
  ServerProcess server;
  auto client = server.client();
  const json doc = body_json(client->Get("/api/config?trajectory=waypoints"));
  const json& t = doc["trajectory"];
  CHECK(t["kind"] == "waypoints");
  for (const char* field : {"points", "times", "speed", "interpolation", "closed", "duration"}) {
    CAPTURE(field);
    CHECK(t.contains(field));
  }
  CHECK(!t.contains("radius"));
  CHECK(t["times"].is_null());
  CHECK(t["points"].size() == 5);
  json request = doc;
  request["controller"] = {{"kind", "ramsete"}};
  request.erase("pso");  // the ramsete's own box
  auto res = post(*client, "/api/simulate", request);
  REQUIRE(res);
  CHECK(res->status == 200);
  const json plain = body_json(client->Get("/api/config"));
  CHECK(plain["trajectory"]["kind"] == "paper");
  CHECK(plain["trajectory"].contains("radius"));
}

TEST_CASE("a waypoint run: simulate, run detail, result and done event carry the warnings") {
  ServerProcess server;
  auto client = server.client();
  json sim = {{"trajectory", kTooFast}, {"controller", {{"kind", "kanayama"}}}};
  const json simulated = body_json(post(*client, "/api/simulate", sim));
  CHECK(simulated["samples"]["t"].size() == 5);  // the last knot, 2 s at Ts 0.4
  CHECK(has_wheel_warning(simulated["warnings"]));
  const json gentle = body_json(post(*client, "/api/simulate", {{"trajectory", kLane}, {"controller", {{"kind", "ramsete"}}}}));
  CHECK(gentle["warnings"] == json::array());
  CHECK(gentle["outcome"] == "completed");

  for (const char* mode : {"online", "offline"}) {
    CAPTURE(mode);
    json body = small_tuning(kTooFast);
    body["tuning"]["mode"] = mode;
    const std::string id = start_run(*client, body);
    REQUIRE(wait_for_status(*client, id, {"done", "failed", "cancelled"}) == "done");
    const json detail = body_json(client->Get("/api/runs/" + id));
    CHECK(has_wheel_warning(detail["warnings"]));
    CHECK(detail["config"]["trajectory"]["points"] == kTooFast["points"]);
    CHECK(detail["config"]["trajectory"]["duration"] == 2.0);
    const json result = body_json(client->Get("/api/runs/" + id + "/result"));
    CHECK(result["warnings"] == detail["warnings"]);
    const SseStream stream = read_events(server.port(), id);
    REQUIRE(stream.saw_done);
    CHECK(stream.events.back().event == "done");
    CHECK(stream.events.back().data["warnings"] == detail["warnings"]);
  }
  const std::string plain = start_run(*client, small_tuning(kLane));
  REQUIRE(wait_for_status(*client, plain, {"done", "failed", "cancelled"}) == "done");
  CHECK(body_json(client->Get("/api/runs/" + plain))["warnings"] == json::array());
}

TEST_CASE("compare runs every kind on a waypoint path, each run with its warnings") {
  ServerProcess server;
  auto client = server.client();
  json body = small_tuning(kTooFast);
  body.erase("controller");
  auto res = post(*client, "/api/compare", body);
  REQUIRE(res);
  REQUIRE(res->status == 201);
  const json group = body_json(res);
  REQUIRE(group["runs"].size() == 4);  // cdnc, kanayama, ramsete, mpc
  for (const json& id : group["runs"]) {
    REQUIRE(wait_for_status(*client, id.get<std::string>(), {"done", "failed", "cancelled"}) == "done");
    const json detail = body_json(client->Get("/api/runs/" + id.get<std::string>()));
    CHECK(detail["config"]["trajectory"]["kind"] == "waypoints");
    CHECK(has_wheel_warning(detail["warnings"]));
  }
}

TEST_CASE("a study on a user's path: a waypoint base varying initial_pose, and a done waypoint run as the base") {
  ServerProcess server;
  auto client = server.client();
  json study = {{"base", {{"trajectory", kLane}, {"controller", {{"kind", "kanayama"}}}}},
                {"trials", 12},
                {"seed", 3},
                {"variations", json::array({{{"field", "initial_pose.x"}, {"uniform", {-0.1, 0.1}}},
                                            {{"field", "initial_pose.y"}, {"normal", {0.0, 0.05}}},
                                            {{"field", "initial_pose.theta"}, {"choice", {-0.3, 0.3}}}})}};
  auto res = post(*client, "/api/studies", study);
  REQUIRE(res);
  REQUIRE_MESSAGE(res->status == 201, res->body);
  const std::string id = body_json(res)["id"].get<std::string>();
  json doc;
  for (int i = 0; i < 600; ++i) {
    doc = body_json(client->Get("/api/studies/" + id));
    if (doc["status"] != "queued" && doc["status"] != "running") break;
    std::this_thread::sleep_for(50ms);
  }
  CAPTURE(doc.dump());
  CHECK(doc["status"] == "done");
  CHECK(doc["completed"] == 12);
  CHECK(doc["base"]["trajectory"]["kind"] == "waypoints");
  CHECK(doc["warnings"] == json::array());
  const std::string lines = client->Get("/api/studies/" + id + "/trials")->body;
  CHECK(std::count(lines.begin(), lines.end(), '\n') == 12);
  CHECK(lines.find("\"outcome\":\"completed\"") != std::string::npos);
  const json paths = body_json(client->Get("/api/studies/" + id + "/paths"))["paths"];
  REQUIRE(paths.size() == 12);
  CHECK(paths[0]["path"].size() > 1);

  // From a done run on a waypoint path: its stored configuration reads back as the base.
  const std::string run = start_run(*client, small_tuning(kTooFast));
  REQUIRE(wait_for_status(*client, run, {"done", "failed", "cancelled"}) == "done");
  json from_run = {{"run", run}, {"trials", 3}, {"variations", json::array({{{"field", "initial_pose.theta"},
                                                                               {"uniform", {-0.2, 0.2}}}})}};
  res = post(*client, "/api/studies", from_run);
  REQUIRE(res);
  REQUIRE_MESSAGE(res->status == 201, res->body);
  const json detail = body_json(client->Get("/api/studies/" + body_json(res)["id"].get<std::string>()));
  CHECK(detail["base"]["trajectory"]["points"] == kTooFast["points"]);
  CHECK(has_wheel_warning(detail["warnings"]));
}

TEST_CASE("a 10 000-point path fits the default body limit and runs") {
  ServerProcess server;
  auto client = server.client(60s);
  // Full-precision coordinates and times, the largest a compact document gets per point.
  json points = json::array(), times = json::array();
  for (int i = 0; i < 10000; ++i) {
    const double a = 2 * M_PI * i / 10000.0;
    points.push_back({-123456.78901234567 + 1000.123456789012 * std::cos(a), -654321.9876543211 + 1000.987654321098 * std::sin(a)});
    times.push_back(i * 99.98765432109876);
  }
  times.push_back(10000 * 99.98765432109876);
  const json body = {{"trajectory", {{"kind", "waypoints"}, {"points", points}, {"times", times}, {"closed", true},
                                      {"duration", 600.0}}}};
  const std::string text = body.dump();
  CAPTURE(text.size());
  CHECK(text.size() < (1u << 20));  // the default --max-body-bytes
  auto res = client->Post("/api/paths/preview", text, "application/json");
  REQUIRE(res);
  REQUIRE(res->status == 200);
  const json doc = body_json(res);
  CHECK(doc["samples"]["x_ref"].size() == 1500);  // 600 s at Ts 0.4
  CHECK(doc["samples"]["x_ref"][0].get<double>() == doctest::Approx(-123456.78901234567 + 1000.123456789012));
  json too_many = body;
  too_many["trajectory"]["points"].push_back({0.0, 0.0});
  too_many["trajectory"]["times"].push_back(2e6);
  check_400(client->Post("/api/paths/preview", too_many.dump(), "application/json"), "trajectory.points",
            "at most 10000 points, got 10001");
}
