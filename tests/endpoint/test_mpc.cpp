// controller.kind mpc over the API (issue 20): simulate with its default weights, the refusal of
// online tuning, an offline-tuned run's plans in its result and its event stream, the solve-time
// histogram on /metrics, the online predictions of the other kinds, and a comparison of four.
#include <doctest/doctest.h>

#include <cmath>

#include "server_process.hpp"

using namespace endpoint;

namespace {

json mpc(json body) {
  body["controller"]["kind"] = "mpc";
  return body;
}

//! A plan as BASELINES.md lists it, with H = `horizon` torque pairs and positions.
void check_plan(const json& plan, std::size_t horizon, double limit = 3.0) {
  CAPTURE(plan.dump());
  REQUIRE(plan.is_object());
  CHECK(plan["t"].is_number());
  CHECK(plan["objective"].is_number());
  CHECK(plan["objective"].get<double>() >= 0);
  CHECK(plan["iterations"].is_number_integer());
  REQUIRE(plan["torques"].size() == horizon);
  REQUIRE(plan["path"].size() == horizon);
  for (const auto& u : plan["torques"]) {
    REQUIRE(u.size() == 2);
    CHECK(std::abs(u[0].get<double>()) <= limit);
    CHECK(std::abs(u[1].get<double>()) <= limit);
  }
  for (const auto& p : plan["path"]) CHECK(p.size() == 2);
}

//! The value of a series without labels in /metrics' text, or -1.
double metric(const std::string& text, const std::string& name) {
  const auto at = text.find("\n" + name + " ");
  if (at == std::string::npos) return -1;
  return std::stod(text.substr(at + name.size() + 2));
}

}  // namespace

TEST_CASE("mpc: POST /api/simulate runs MPC with its default weights and reports each plan") {
  ServerProcess server;
  auto client = server.client();
  const json body = {{"controller", {{"kind", "mpc"}}}, {"trajectory", {{"duration", 4.0}}}};
  auto res = client->Post("/api/simulate", body.dump(), "application/json");
  REQUIRE(res);
  REQUIRE_MESSAGE(res->status == 200, res->body);
  const json doc = body_json(res);
  CHECK(doc["weights"] == json{40, 20, 0, 1, 0});
  REQUIRE(doc["plans"].size() == 10);
  for (std::size_t k = 0; k < 10; ++k) {
    check_plan(doc["plans"][k], 20);
    CHECK(doc["plans"][k]["t"].get<double>() == doctest::Approx(doc["samples"]["t"][k].get<double>()));
  }
  // The applied torques are each plan's first pair.
  CHECK(doc["samples"]["tau_right"][3] == doc["plans"][3]["torques"][0][0]);
  // Other kinds name the weights they ran with, and have no plans.
  auto kanayama = client->Post("/api/simulate", json{{"controller", {{"kind", "kanayama"}}}}.dump(), "application/json");
  REQUIRE(kanayama);
  CHECK(body_json(kanayama)["weights"] == json{1, 4, 2, 2.5, 2.5});
  CHECK_FALSE(body_json(kanayama).contains("plans"));
  // Bad settings and weights are 400s naming the field.
  auto bad = client->Post("/api/simulate",
                          mpc(json{{"controller", {{"mpc", {{"max_iterations", 0}}}}}}).dump(), "application/json");
  REQUIRE(bad);
  CHECK(bad->status == 400);
  CHECK(body_json(bad)["field"] == "controller.mpc.max_iterations");
  auto weights = client->Post("/api/simulate", mpc(json{{"weights", {1, 1, 1, 101, 0}}}).dump(), "application/json");
  REQUIRE(weights);
  CHECK(weights->status == 400);
  CHECK(body_json(weights)["field"] == "weights[3]");
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("mpc: a run with tuning.mode online is refused naming tuning.mode, and nothing starts") {
  ServerProcess server;
  auto client = server.client();
  json body = mpc(online_small());
  auto res = client->Post("/api/runs", body.dump(), "application/json");
  REQUIRE(res);
  CHECK(res->status == 400);
  const json doc = body_json(res);
  CHECK(doc["field"] == "tuning.mode");
  CHECK(doc["error"].get<std::string>().find("offline") != std::string::npos);
  CHECK(body_json(client->Get("/api/runs"))["runs"].empty());
  // GET /api/config?kind=mpc is a configuration a run accepts as it is (mode offline).
  const json config = body_json(client->Get("/api/config?kind=mpc"));
  CHECK(config["tuning"]["mode"] == "offline");
  CHECK(config["controller"]["mpc"] == json{{"discount", 1.0}, {"max_iterations", 50}, {"tolerance", 1e-8}});
  CHECK(config["pso"]["upper"] == json{1000, 1000, 1000, 100, 10000});
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("mpc: an offline-tuned run streams each sample's plan before it, keeps them in its result") {
  ServerProcess server;
  auto client = server.client();
  json body = mpc(offline_small());
  body["tuning"]["horizon"] = 6;
  const std::string id = start_run(*client, body);
  REQUIRE(wait_for_status(*client, id, {"done", "failed", "cancelled"}, 60s) == "done");
  const json result = body_json(client->Get("/api/runs/" + id + "/result"));
  CHECK(result["kind"] == "mpc");
  CHECK(result["weights"].size() == 5);
  REQUIRE(result["plans"].size() == 20);
  for (const auto& plan : result["plans"]) {
    check_plan(plan, 6);
    CHECK_FALSE(plan.contains("solve_seconds"));  // not deterministic: only in the stream
  }
  const SseStream stream = read_events(server.port(), id);
  REQUIRE(stream.saw_done);
  std::vector<const SseEvent*> plans;
  std::size_t samples = 0;
  for (std::size_t i = 0; i < stream.events.size(); ++i) {
    const SseEvent& e = stream.events[i];
    if (e.event == "plan") {
      plans.push_back(&e);
      REQUIRE(i + 1 < stream.events.size());
      CHECK(stream.events[i + 1].event == "sample");  // each plan just before its sample
      CHECK(stream.events[i + 1].data["t"] == e.data["t"]);
      CHECK(e.data["solve_seconds"].get<double>() >= 0);
    }
    if (e.event == "sample") ++samples;
  }
  REQUIRE(plans.size() == 20);
  CHECK(samples == 20);
  for (std::size_t k = 0; k < plans.size(); ++k) {
    json plan = plans[k]->data;
    plan.erase("solve_seconds");
    CHECK(plan == result["plans"][k]);
  }
  // Every solve is in the histogram.
  const std::string text = client->Get("/metrics")->body;
  CHECK(text.find("# TYPE cdnc_mpc_solve_seconds histogram") != std::string::npos);
  CHECK(metric(text, "cdnc_mpc_solve_seconds_count") >= 20);
  CHECK(metric(text, "cdnc_mpc_solve_seconds_sum") > 0);
  CHECK(text.find("cdnc_mpc_solve_seconds_bucket{le=\"+Inf\"}") != std::string::npos);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("an online-tuned run streams and keeps the global best's predicted horizon per sample") {
  ServerProcess server;
  auto client = server.client();
  json body = online_small();
  body["controller"]["kind"] = "kanayama";
  const std::string id = start_run(*client, body);
  REQUIRE(wait_for_status(*client, id, {"done", "failed", "cancelled"}) == "done");
  const json result = body_json(client->Get("/api/runs/" + id + "/result"));
  const std::size_t horizon = body_json(client->Get("/api/runs/" + id))["config"]["tuning"]["horizon"];
  const std::size_t n = result["samples"]["t"].size();
  REQUIRE(result["predictions"].size() == n);
  for (const auto& path : result["predictions"]) CHECK(path.size() == horizon);
  CHECK_FALSE(result.contains("plans"));
  const SseStream stream = read_events(server.port(), id);
  std::size_t predictions = 0;
  for (std::size_t i = 0; i < stream.events.size(); ++i) {
    const SseEvent& e = stream.events[i];
    if (e.event != "prediction") continue;
    CHECK(e.data["path"] == result["predictions"][predictions]);
    CHECK(e.data["t"].get<double>() == doctest::Approx(result["samples"]["t"][predictions].get<double>()));
    ++predictions;
  }
  CHECK(predictions == n);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("mpc: POST /api/compare runs four kinds; online, mpc runs its default weights") {
  ServerProcess server;
  auto client = server.client();
  auto res = client->Post("/api/compare", online_small().dump(), "application/json");
  REQUIRE(res);
  REQUIRE_MESSAGE(res->status == 201, res->body);
  const json doc = body_json(res);
  REQUIRE(doc["runs"].size() == 4);
  const std::string id = doc["runs"][3];
  for (const auto& run : doc["runs"]) {
    REQUIRE(wait_for_status(*client, run.get<std::string>(), {"done", "failed", "cancelled"}) == "done");
  }
  const json detail = body_json(client->Get("/api/runs/" + id));
  CHECK(detail["kind"] == "mpc");
  CHECK(detail["config"]["tuning"]["mode"] == "online");
  CHECK(detail["weights"] == json{40, 20, 0, 1, 0});
  const json result = body_json(client->Get("/api/runs/" + id + "/result"));
  CHECK(result["iterations"]["iteration"].empty());
  CHECK(result["plans"].size() == result["samples"]["t"].size());
  // The same run as POST /api/simulate of mpc with its defaults on that configuration.
  json simulate = mpc(online_small());
  auto plain = client->Post("/api/simulate", simulate.dump(), "application/json");
  REQUIRE(plain);
  CHECK(body_json(plain)["mse"] == result["mse"]);
  CHECK(server.stop(SIGTERM, 2s));
}
