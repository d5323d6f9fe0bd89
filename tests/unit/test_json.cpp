#include <doctest/doctest.h>

#include "cdnc/io/json.hpp"

using namespace cdnc;
using io::json;

namespace {
std::string field_of(const std::function<void()>& call) {
  try {
    call();
  } catch (const ConfigError& e) {
    return e.field() + ": " + e.what();
  }
  return "(accepted)";
}
}  // namespace

TEST_CASE("a partial document merges over the defaults") {
  const Config c = io::config_from_json(json::parse(R"({"robot": {"mass": 12.5}, "trajectory": {"kind": "circle"}})"));
  CHECK(c.robot.mass == 12.5);
  CHECK(c.robot.inertia == 0.34);
  CHECK(c.trajectory.kind == TrajectoryKind::circle);
  CHECK(c.trajectory.radius == 1.0);
  CHECK(c.pso.particles == 20);
}

TEST_CASE("config round-trips through JSON with every field filled in") {
  Config c;
  c.pso.seed = 123456789012345ULL;
  c.tuning.mode = TuningMode::offline;
  c.tuning.rescatter = false;
  const json doc = io::config_to_json(c);
  CHECK(doc["pso"]["lower"].size() == 17);
  CHECK(doc["tuning"]["cost_weights"].size() == 5);
  CHECK(io::config_to_json(io::config_from_json(doc)) == doc);
}

TEST_CASE("input errors name the dotted field") {
  auto config = [](const char* text) { return [text] { io::config_from_json(io::parse_document(text)); }; };
  CHECK(field_of(config(R"({"robot": {"mas": 1}})")).rfind("robot.mas: unknown field robot.mas", 0) == 0);
  CHECK(field_of(config(R"({"colour": 1})")).rfind("colour: unknown field colour", 0) == 0);
  CHECK(field_of(config(R"({"robot": {"mass": "heavy"}})")) == "robot.mass: robot.mass must be a number, got a string");
  CHECK(field_of(config(R"({"robot": 3})")) == "robot: robot must be an object, got a number");
  CHECK(field_of(config(R"({"pso": {"particles": 2.5}})")) == "pso.particles: pso.particles must be an integer, got 2.5");
  CHECK(field_of(config(R"({"pso": {"particles": 0}})")) == "pso.particles: pso.particles must be between 1 and 1000, got 0");
  CHECK(field_of(config(R"({"pso": {"lower": [1, 2]}})")) == "pso.lower: pso.lower must be an array of 17 numbers, got 2 values");
  CHECK(field_of(config(R"({"sample_time": 1e999})")).rfind(": number out of range", 0) == 0);
  CHECK(field_of(config(R"({"trajectory": {"kind": "square"}})")).find("trajectory.kind must be one of") != std::string::npos);
  CHECK(field_of(config(R"({"tuning": {"mode": "sometimes"}})")).find("tuning.mode must be \"online\" or \"offline\"") != std::string::npos);
  CHECK(field_of(config(R"({"tuning": {"rescatter": 1}})")) == "tuning.rescatter: tuning.rescatter must be true or false, got a number");
  CHECK(field_of(config(R"({"pso": {"seed": -1}})")).rfind("pso.seed:", 0) == 0);
  CHECK(field_of(config("{\"robot\": ")).rfind(": malformed JSON", 0) == 0);
  CHECK(field_of(config("[1, 2]")) == ": the document must be a JSON object, got an array");
  CHECK(field_of(config("{\"x\": NaN}")).rfind(": malformed JSON", 0) == 0);
}

TEST_CASE("simulate requests take weights or torques") {
  auto request = [](const char* text) { return [text] { io::simulate_request_from_json(io::parse_document(text)); }; };
  CHECK(field_of(request("{}")).rfind("weights: give either weights", 0) == 0);
  CHECK(field_of(request(R"({"weights": [1, 2, 3]})")) == "weights: weights must be an array of 17 numbers, got 3 values");
  CHECK(field_of(request(R"({"torques": [[1, 2], [3]]})")) == "torques[1]: torques[1] must be an array of 2 numbers, got 1 values");
  CHECK(field_of(request(R"({"torques": []})")).rfind("torques: torques must be a non-empty array", 0) == 0);
  CHECK(field_of(request(R"({"torques": [[0, 0]], "weights": []})")).rfind("torques: give either", 0) == 0);
  const auto r = io::simulate_request_from_json(io::parse_document(R"({"torques": [[0.1, 0.2], [0.3, 0.4]]})"));
  REQUIRE(r.torques);
  CHECK(io::run(r).samples.size() == 2);
  const auto too_many = io::simulate_request_from_json(io::parse_document(
      R"({"trajectory": {"duration": 0.8}, "torques": [[0, 0], [0, 0], [0, 0]]})"));
  CHECK(field_of([&] { io::run(too_many); }) == "torques: torques must have at most 2 pairs (one a sample), got 3");
}

TEST_CASE("results as columns and CSV") {
  const auto request = io::simulate_request_from_json(io::parse_document(R"({"torques": [[0.1, 0.2], [0.3, 0.4]]})"));
  const SimulationResult result = io::run(request);
  const json doc = io::result_to_json(result);
  CHECK(doc["samples"].size() == 17);
  CHECK(doc["samples"]["tau_left"][1] == 0.4);
  CHECK(doc["outcome"] == "completed");
  const std::string csv = io::samples_to_csv(result.samples);
  CHECK(csv.rfind("t,x,y,theta,v,omega,wheel_right,wheel_left,tau_right,tau_left,x_ref,y_ref,theta_ref,e_x,e_y,e_theta,cost\n0,0.2,0,", 0) == 0);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 3);
  CHECK(io::sample_to_json(result.samples[0])["x"] == 0.2);
}
