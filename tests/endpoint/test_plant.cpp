// The real plant on the API (PLANT.md): the section accepted and echoed with the values in use,
// each bad field a 400 naming it, the measured and applied columns in results, CSV and events,
// engine mujoco with its warning, and studies that vary a plant field.
#include <doctest/doctest.h>

#include <sstream>

#include "server_process.hpp"

using namespace endpoint;

namespace {

json realistic_plant() {
  return {{"sensing", {{"latency", 0.08}, {"position_noise", 0.01}}},
          {"actuator", {{"time_constant", 0.05}}},
          {"robot", {{"mass", 12.0}}}};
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

TEST_CASE("GET /api/config documents the plant section with its defaults") {
  ServerProcess server;
  auto client = server.client();
  const json plant = body_json(client->Get("/api/config"))["plant"];
  CHECK(plant["engine"] == "model");
  CHECK(plant["robot"] == json{{"mass", nullptr}, {"inertia", nullptr}, {"wheel_radius", nullptr},
                               {"track_width", nullptr}});
  CHECK(plant["substeps"] == 10);  // the configuration's substeps, in use
  CHECK(plant["sensing"]["latency"] == 0.0);
  CHECK(plant["sensing"]["seed"] == 1);
  CHECK(plant["actuator"] == json{{"latency", 0.0}, {"time_constant", 0.0}});
  CHECK(plant["mujoco"] == json{{"timestep", 0.001}, {"integrator", "euler"}, {"friction", 1.0}, {"wheel_mass", 0.05}});
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a run on a realistic plant echoes it and reports what the controller saw and the motors applied") {
  ServerProcess server;
  auto client = server.client();
  json body = online_small();
  body["plant"] = realistic_plant();
  // A plant step of sample_time / 10: the latency is two of them.
  body["plant"]["substeps"] = 10;
  body["plant"]["sensing"]["latency"] = 0.2 * body.value("sample_time", 0.4);
  const std::string id = start_run(*client, body);
  REQUIRE(wait_for_status(*client, id, {"done", "failed", "cancelled"}) == "done");

  const json run = body_json(client->Get("/api/runs/" + id));
  const json plant = run["config"]["plant"];
  CHECK(plant["sensing"]["latency"] == body["plant"]["sensing"]["latency"]);
  CHECK(plant["robot"]["mass"] == 12.0);
  CHECK(plant["robot"]["inertia"].is_null());  // left null: the nominal robot's
  CHECK(plant["substeps"] == 10);

  const json result = body_json(client->Get("/api/runs/" + id + "/result"));
  for (const char* column : {"x_meas", "y_meas", "theta_meas", "v_meas", "omega_meas", "tau_right_applied",
                             "tau_left_applied"}) {
    CAPTURE(column);
    REQUIRE(result["samples"].contains(column));
    CHECK(result["samples"][column].size() == result["samples"]["t"].size());
  }
  auto csv = client->Get("/api/runs/" + id + "/result.csv");
  REQUIRE(csv);
  std::istringstream lines(csv->body);
  std::string header;
  std::getline(lines, header);
  CHECK(header.find(",x_meas,y_meas,theta_meas,v_meas,omega_meas,tau_right_applied,tau_left_applied") !=
        std::string::npos);

  const SseStream stream = read_events(server.port(), id);
  bool sample_seen = false;
  for (const SseEvent& e : stream.events) {
    if (e.event != "sample") continue;
    sample_seen = true;
    CHECK(e.data.contains("x_meas"));
    CHECK(e.data.contains("tau_left_applied"));
  }
  CHECK(sample_seen);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a run on the model without a plant section carries no plant columns") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, online_small());
  REQUIRE(wait_for_status(*client, id, {"done", "failed", "cancelled"}) == "done");
  const json samples = body_json(client->Get("/api/runs/" + id + "/result"))["samples"];
  CHECK_FALSE(samples.contains("x_meas"));
  CHECK_FALSE(samples.contains("tau_right_applied"));
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("bad plant fields are 400s naming the field, the value and the rule") {
  ServerProcess server;
  auto client = server.client();
  const auto post = [&](const json& plant) {
    return client->Post("/api/runs", json{{"plant", plant}}.dump(), "application/json");
  };
  check_400(post({{"sensing", {{"latency", 0.05}}}}), "plant.sensing.latency", "must be a multiple of");
  check_400(post({{"engine", "bullet"}}), "plant.engine", "\"model\" or \"mujoco\"");
  check_400(post({{"mujoco", {{"timestep", 0.003}}}}), "plant.mujoco.timestep", "must divide sample_time");
  check_400(post({{"actuator", {{"time_constant", -1}}}}), "plant.actuator.time_constant", "between 0 and 10");
  check_400(post({{"robot", {{"colour", 1}}}}), "plant.robot.colour", "unknown field plant.robot.colour");
  check_400(post({{"sensing", {{"seed", 1.5}}}}), "plant.sensing.seed", "integer");
  const auto simulate = client->Post("/api/simulate",
                                     json{{"controller", {{"kind", "kanayama"}}}, {"plant", {{"substeps", 0}}}}.dump(),
                                     "application/json");
  check_400(simulate, "plant.substeps", "between 1 and 10000");
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("POST /api/simulate on engine mujoco warns that the disturbance is not applied") {
  ServerProcess server;
  auto client = server.client();
  const json body = {{"controller", {{"kind", "kanayama"}}},
                     {"trajectory", {{"duration", 8.0}}},
                     {"plant", {{"engine", "mujoco"}, {"mujoco", {{"friction", 0.8}}}}}};
  auto result = client->Post("/api/simulate", body.dump(), "application/json");
  REQUIRE(result);
  REQUIRE(result->status == 200);
  const json doc = body_json(result);
  CHECK(doc["outcome"] == "completed");
  CHECK(doc["samples"]["t"].size() == 20);
  bool warned = false;
  for (const json& w : doc["warnings"]) warned = warned || w["field"] == "disturbance.amplitude";
  CHECK(warned);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a study varies a plant field on its step grid, and refuses a continuous draw of a latency") {
  ServerProcess server;
  auto client = server.client();
  json base = {{"controller", {{"kind", "kanayama"}}}, {"trajectory", {{"duration", 8.0}}}};
  json study = {{"base", base},
                {"trials", 4},
                {"variations", {{{"field", "plant.sensing.latency"}, {"choice", {0.0, 0.2, 0.4}}}}}};
  auto accepted = client->Post("/api/studies", study.dump(), "application/json");
  REQUIRE(accepted);
  CHECK(accepted->status == 201);
  study["variations"] = {{{"field", "plant.sensing.latency"}, {"uniform", {0.0, 0.4}}}};
  check_400(client->Post("/api/studies", study.dump(), "application/json"), "variations[0].distribution",
            "vary it by choice");
  study["variations"] = {{{"field", "plant.sensing.latency"}, {"choice", {0.0, 0.05}}}};
  check_400(client->Post("/api/studies", study.dump(), "application/json"), "variations[0].choice",
            "must be a multiple of");
  CHECK(server.stop(SIGTERM, 2s));
}
