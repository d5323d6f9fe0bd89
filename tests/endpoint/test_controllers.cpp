// Controller kinds on the API: the catalogue, per-kind configuration, the scorecard in every
// view of a run, wrong-length parameter vectors, and POST /api/compare with its groups (the mpc
// kind's own routes: test_mpc.cpp).
#include <doctest/doctest.h>

#include <cmath>

#include "server_process.hpp"

using namespace endpoint;

namespace {

const std::set<std::string> kMetrics = {"mse", "rms_position", "max_position", "rms_heading",
                                        "iae_position", "effort", "saturated", "wheel_limited"};

void check_metrics(const json& metrics, bool settled = true) {
  REQUIRE(metrics.is_object());
  std::set<std::string> keys;
  for (const auto& [key, value] : metrics.items()) keys.insert(key);
  CHECK(keys == kMetrics);
  for (const auto& key : kMetrics) {
    CAPTURE(key);
    const bool settled_figure = key == "rms_position" || key == "max_position" || key == "rms_heading";
    if (settled_figure && !settled) {
      CHECK(metrics[key].is_null());
    } else {
      CHECK(metrics[key].is_number());
    }
  }
}

void check_400(const httplib::Result& result, const std::string& field, const std::string& message) {
  REQUIRE(result);
  CHECK(result->status == 400);
  const json doc = body_json(result);
  CHECK(doc["field"] == field);
  CAPTURE(doc.dump());
  CHECK(doc["error"].get<std::string>().find(message) != std::string::npos);
}

json with_kind(json body, const char* kind) {
  body["controller"]["kind"] = kind;
  return body;
}

}  // namespace

TEST_CASE("GET /api/controllers lists the kinds with names, units, defaults and boxes") {
  ServerProcess server;
  auto client = server.client();
  auto result = client->Get("/api/controllers");
  REQUIRE(result);
  CHECK(result->status == 200);
  const json list = body_json(result)["controllers"];
  REQUIRE(list.size() == 4);
  CHECK(list[0]["kind"] == "cdnc");
  CHECK(list[0]["parameters"].size() == 17);
  CHECK(list[0]["units"].size() == 17);
  CHECK(list[0]["defaults"].is_null());
  CHECK(list[0]["lower"].size() == 17);
  CHECK(list[1] == json{{"kind", "kanayama"},
                        {"parameters", {"k_x", "k_y", "k_theta", "k_v", "k_omega"}},
                        {"units", {"1/s", "1/m²", "1/m", "1/s", "1/s"}},
                        {"defaults", {1, 4, 2, 2.5, 2.5}},
                        {"lower", {0, 0, 0, 0, 0}},
                        {"upper", {10, 20, 10, 5, 5}}});
  CHECK(list[2] == json{{"kind", "ramsete"},
                        {"parameters", {"b", "zeta", "k_v", "k_omega"}},
                        {"units", {"rad²/m²", "1", "1/s", "1/s"}},
                        {"defaults", {2, 0.7, 2.5, 2.5}},
                        {"lower", {0, 0, 0, 0}},
                        {"upper", {10, 1, 5, 5}}});
  CHECK(list[3] == json{{"kind", "mpc"},
                        {"parameters", {"q_x", "q_y", "q_theta", "q_w", "q_T"}},
                        {"units", {"1/m²", "1/m²", "1/rad²", "s²/rad²", "1/m²"}},
                        {"defaults", {40, 20, 0, 1, 0}},
                        {"lower", {0, 0, 0, 0, 0}},
                        {"upper", {1000, 1000, 1000, 100, 10000}}});
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("GET /api/config?kind=K gives that kind's default configuration") {
  ServerProcess server;
  auto client = server.client();
  const json cdnc = body_json(client->Get("/api/config"));
  CHECK(cdnc["controller"]["kind"] == "cdnc");
  CHECK(cdnc["pso"]["lower"].size() == 17);
  CHECK(cdnc["scorecard"]["settle_time"] == 10.0);
  const json kanayama = body_json(client->Get("/api/config?kind=kanayama"));
  CHECK(kanayama["controller"]["kind"] == "kanayama");
  CHECK(kanayama["pso"]["upper"] == json{10, 20, 10, 5, 5});
  const json ramsete = body_json(client->Get("/api/config?kind=ramsete"));
  CHECK(ramsete["pso"]["upper"] == json{10, 1, 5, 5});
  CHECK(ramsete["robot"] == cdnc["robot"]);
  check_400(client->Get("/api/config?kind=pid"), "kind", "kind must be one of \"cdnc\", \"kanayama\", \"ramsete\", \"mpc\"");
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("POST /api/simulate: a baseline without weights uses its textbook gains, with the scorecard") {
  ServerProcess server;
  auto client = server.client();
  for (auto [kind_, mse] : {std::pair{"kanayama", 0.4010}, {"ramsete", 0.3177}}) {
    const auto kind = kind_;  // clang 14 cannot capture a structured binding (CAPTURE)
    CAPTURE(kind);
    auto result = client->Post("/api/simulate", json{{"controller", {{"kind", kind}}}}.dump(), "application/json");
    REQUIRE(result);
    REQUIRE_MESSAGE(result->status == 200, result->body);
    const json doc = body_json(result);
    CHECK(doc["mse"].get<double>() == doctest::Approx(mse).epsilon(2e-4));
    check_metrics(doc["metrics"]);
    CHECK(doc["metrics"]["mse"] == doc["mse"]);
    CHECK(doc["metrics"]["rms_position"].get<double>() < 0.1);  // centimetres, not metres
  }
  // Short run: nothing settled after 10 s, so the settled figures are null.
  auto result = client->Post("/api/simulate",
                             json{{"controller", {{"kind", "ramsete"}}}, {"trajectory", {{"duration", 4.0}}}}.dump(),
                             "application/json");
  REQUIRE(result);
  check_metrics(body_json(result)["metrics"], false);
  // The CDNC still needs weights.
  check_400(client->Post("/api/simulate", "{}", "application/json"), "weights", "give either weights (17 numbers)");
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("wrong-length weights, pso.lower and pso.upper are 400s naming the field and the length") {
  ServerProcess server;
  auto client = server.client();
  json seventeen = json::array();
  for (int i = 0; i < 17; ++i) seventeen.push_back(0.1);
  check_400(client->Post("/api/simulate",
                         json{{"controller", {{"kind", "kanayama"}}}, {"weights", seventeen}}.dump(), "application/json"),
            "weights", "weights must have 5 values for controller.kind kanayama, got 17");
  check_400(client->Post("/api/simulate", json{{"weights", {1, 2, 3, 4}}}.dump(), "application/json"), "weights",
            "weights must have 17 values for controller.kind cdnc, got 4");
  // The kind after the box in the document: still the kind's length.
  check_400(client->Post("/api/runs",
                         json{{"pso", {{"lower", {0, 0, 0, 0, 0}}}}, {"controller", {{"kind", "ramsete"}}}}.dump(),
                         "application/json"),
            "pso.lower", "pso.lower must have 4 values for controller.kind ramsete, got 5");
  check_400(client->Post("/api/runs", json{{"controller", {{"kind", "kanayama"}}}, {"pso", {{"upper", seventeen}}}}.dump(),
                         "application/json"),
            "pso.upper", "pso.upper must have 5 values for controller.kind kanayama, got 17");
  check_400(client->Post("/api/runs", json{{"controller", {{"kind", "lqr"}}}}.dump(), "application/json"),
            "controller.kind", "controller.kind must be one of \"cdnc\", \"kanayama\", \"ramsete\", \"mpc\", got \"lqr\"");
  check_400(client->Post("/api/runs", json{{"scorecard", {{"settle_time", -2}}}}.dump(), "application/json"),
            "scorecard.settle_time", "scorecard.settle_time must be between 0 and 1000000, got -2");
  const json list = body_json(client->Get("/api/runs"));
  CHECK(list["runs"].empty());  // nothing was started
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a baseline run carries its kind and scorecard in detail, list, result and done event") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, with_kind(offline_small(), "kanayama"));
  const json early = body_json(client->Get("/api/runs/" + id));
  CHECK(early["kind"] == "kanayama");
  CHECK(early["group"].is_null());
  if (early["status"] != "done") CHECK(early["metrics"].is_null());
  REQUIRE(wait_for_status(*client, id, {"done", "failed", "cancelled"}) == "done");

  const json detail = body_json(client->Get("/api/runs/" + id));
  check_metrics(detail["metrics"], false);  // 2 s run: nothing settled after 10 s
  CHECK(detail["weights"].size() == 5);
  CHECK(detail["config"]["controller"]["kind"] == "kanayama");
  CHECK(detail["metrics"]["mse"] == detail["mse"]);

  const json result = body_json(client->Get("/api/runs/" + id + "/result"));
  CHECK(result["kind"] == "kanayama");
  CHECK(result["weights"].size() == 5);
  CHECK(result["metrics"] == detail["metrics"]);

  const json entry = body_json(client->Get("/api/runs"))["runs"][0];
  CHECK(entry["kind"] == "kanayama");
  CHECK(entry["group"].is_null());
  CHECK(entry["metrics"] == detail["metrics"]);

  const SseStream stream = read_events(server.port(), id);
  REQUIRE(stream.saw_done);
  const json done = stream.events.back().data;
  CHECK(done["status"] == "done");
  CHECK(done["mse"] == detail["mse"]);
  CHECK(done["metrics"] == detail["metrics"]);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("POST /api/compare starts one run per kind as a group, listed by ?group=") {
  ServerProcess server;
  auto client = server.client();
  const std::string lone = start_run(*client, offline_small());
  auto result = client->Post("/api/compare", offline_small().dump(), "application/json");
  REQUIRE(result);
  REQUIRE_MESSAGE(result->status == 201, result->body);
  const json doc = body_json(result);
  CHECK(doc["group"] == 1);
  REQUIRE(doc["runs"].size() == 4);
  const std::vector<std::string> kinds = {"cdnc", "kanayama", "ramsete", "mpc"};
  const std::vector<std::size_t> lengths = {17, 5, 4, 5};
  for (std::size_t i = 0; i < 4; ++i) {
    const std::string id = doc["runs"][i];
    CAPTURE(id);
    REQUIRE(wait_for_status(*client, id, {"done", "failed", "cancelled"}) == "done");
    const json run = body_json(client->Get("/api/runs/" + id));
    CHECK(run["kind"] == kinds[i]);
    CHECK(run["group"] == 1);
    CHECK(run["weights"].size() == lengths[i]);
    CHECK(run["config"]["pso"]["upper"].size() == lengths[i]);
    CHECK(run["config"]["pso"]["particles"] == 4);  // the document's other settings
    check_metrics(run["metrics"], false);
  }
  const json grouped = body_json(client->Get("/api/runs?group=1"));
  REQUIRE(grouped["runs"].size() == 4);
  std::set<std::string> ids;
  for (const auto& entry : grouped["runs"]) {
    ids.insert(entry["id"].get<std::string>());
    CHECK(entry["group"] == 1);
    CHECK(entry["metrics"].is_object());
  }
  CHECK(ids == std::set<std::string>{doc["runs"][0], doc["runs"][1], doc["runs"][2], doc["runs"][3]});
  CHECK(ids.count(lone) == 0);
  CHECK(body_json(client->Get("/api/runs"))["runs"].size() == 5);
  CHECK(body_json(client->Get("/api/runs?group=7"))["runs"].empty());
  check_400(client->Get("/api/runs?group=abc"), "group", "group must be a compare group id");

  auto second = client->Post("/api/compare", online_small().dump(), "application/json");
  REQUIRE(second);
  CHECK(second->status == 201);
  CHECK(body_json(second)["group"] == 2);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("POST /api/compare refuses per-kind fields, and starts nothing") {
  ServerProcess server;
  auto client = server.client();
  json with_box = offline_small();
  with_box["pso"]["lower"] = {0, 0, 0, 0, 0};
  check_400(client->Post("/api/compare", with_box.dump(), "application/json"), "pso.lower",
            "pso.lower cannot be given to compare");
  json with_upper = offline_small();
  with_upper["pso"]["upper"] = {1, 1, 1, 1};
  check_400(client->Post("/api/compare", with_upper.dump(), "application/json"), "pso.upper",
            "pso.upper cannot be given to compare");
  check_400(client->Post("/api/compare", with_kind(offline_small(), "ramsete").dump(), "application/json"),
            "controller.kind", "controller.kind cannot be given to compare");
  json with_weights = offline_small();
  with_weights["weights"] = {1, 4, 2, 2.5, 2.5};
  check_400(client->Post("/api/compare", with_weights.dump(), "application/json"), "weights",
            "weights cannot be given to compare");
  json bad_factor = offline_small();
  bad_factor["realtime_factor"] = -1;
  check_400(client->Post("/api/compare", bad_factor.dump(), "application/json"), "realtime_factor",
            "realtime_factor must be");
  CHECK(body_json(client->Get("/api/runs"))["runs"].empty());
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("POST /api/compare is 503 and starts none when the queue cannot take all four") {
  ServerProcess server({"--max-runs", "1", "--max-queued", "2"});
  auto client = server.client();
  const std::string running = start_run(*client, long_paced());
  REQUIRE(wait_for_status(*client, running, {"running"}) == "running");
  auto result = client->Post("/api/compare", long_paced().dump(), "application/json");
  REQUIRE(result);
  CHECK(result->status == 503);
  CHECK(result->get_header_value("Retry-After") == "5");  // a client may come back
  CHECK(body_json(result)["error"].get<std::string>().find("queued") != std::string::npos);
  CHECK(body_json(client->Get("/api/runs"))["runs"].size() == 1);  // only the running one
  CHECK(server.stop(SIGTERM, 2s));
}
