#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <limits>

#include "cdnc/io/json.hpp"
#include "cdnc/reference/reference_steps.hpp"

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
  c.tuning.first_weight = 3.5;
  c.tuning.horizon_cost_weights = {9, 8, 7, 6, 0.5};
  const json doc = io::config_to_json(c);
  CHECK(doc["pso"]["lower"].size() == 17);
  CHECK(doc["tuning"]["cost_weights"].size() == 5);
  CHECK(doc["tuning"]["first_weight"] == 3.5);
  CHECK(doc["tuning"]["horizon_cost_weights"] == json::array({9, 8, 7, 6, 0.5}));
  const Config back = io::config_from_json(doc);
  CHECK(back.tuning.first_weight == 3.5);
  CHECK(back.tuning.horizon_cost_weights == c.tuning.horizon_cost_weights);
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
  CHECK(field_of(config(R"({"pso": {"lower": [1, 2]}})")) == "pso.lower: pso.lower must have 17 values for controller.kind cdnc, got 2");
  CHECK(field_of(config(R"({"sample_time": 1e999})")).rfind(": number out of range", 0) == 0);
  CHECK(field_of(config(R"({"trajectory": {"kind": "square"}})")).find("trajectory.kind must be one of") != std::string::npos);
  CHECK(field_of(config(R"({"tuning": {"mode": "sometimes"}})")).find("tuning.mode must be \"online\" or \"offline\"") != std::string::npos);
  CHECK(field_of(config(R"({"tuning": {"rescatter": 1}})")) == "tuning.rescatter: tuning.rescatter must be true or false, got a number");
  CHECK(field_of(config(R"({"tuning": {"first_weight": "20"}})")).rfind("tuning.first_weight: ", 0) == 0);
  CHECK(field_of(config(R"({"tuning": {"horizon_cost_weights": [1, 1, 1]}})")).rfind("tuning.horizon_cost_weights: ", 0) == 0);
  CHECK(field_of(config(R"({"pso": {"seed": -1}})")) ==
        "pso.seed: pso.seed must be an integer in [0, 9007199254740992], got -1");
  // 2^53 is the last seed: 2^53 + 1 rounds to it as a double, but is refused (exact comparison).
  CHECK(field_of(config(R"({"pso": {"seed": 9007199254740993}})")) ==
        "pso.seed: pso.seed must be an integer in [0, 9007199254740992], got 9007199254740993");
  CHECK(io::config_from_json(io::parse_document(R"({"pso": {"seed": 9007199254740992}})")).pso.seed ==
        9007199254740992ULL);
  CHECK(field_of(config(R"({"substeps": 3000000000})")) ==
        "substeps: substeps must be an integer in [-2147483648, 2147483647], got 3000000000");
  // The caller's own fields are among those listed as known.
  CHECK(field_of([] { io::simulate_request_from_json(io::parse_document(R"({"colour": 1})")); })
            .find("(known here: controller, disturbance, initial_pose, plant, pso, robot, sample_time, "
                  "scorecard, substeps, torques, trajectory, tuning, weights)") != std::string::npos);
  CHECK(field_of(config("{\"robot\": ")).rfind(": malformed JSON", 0) == 0);
  CHECK(field_of(config("[1, 2]")) == ": the document must be a JSON object, got an array");
  CHECK(field_of(config("{\"x\": NaN}")).rfind(": malformed JSON", 0) == 0);
}

TEST_CASE("simulate requests take weights or torques") {
  auto request = [](const char* text) { return [text] { io::simulate_request_from_json(io::parse_document(text)); }; };
  CHECK(field_of(request("{}")).rfind("weights: give either weights", 0) == 0);
  CHECK(field_of(request(R"({"weights": [1, 2, 3]})")) == "weights: weights must have 17 values for controller.kind cdnc, got 3");
  CHECK(field_of(request(R"({"torques": [[1, 2], [3]]})")) == "torques[1]: torques[1] must be an array of 2 numbers, got 1 values");
  CHECK(field_of(request(R"({"torques": []})")).rfind("torques: torques must be a non-empty array", 0) == 0);
  CHECK(field_of(request(R"({"torques": [[0, 0]], "weights": []})")).rfind("torques: give either", 0) == 0);
  const auto r = io::simulate_request_from_json(io::parse_document(R"({"torques": [[0.1, 0.2], [0.3, 0.4]]})"));
  REQUIRE(r.torques);
  CHECK(simulate(r).samples.size() == 2);
  const auto too_many = io::simulate_request_from_json(io::parse_document(
      R"({"trajectory": {"duration": 0.8}, "torques": [[0, 0], [0, 0], [0, 0]]})"));
  CHECK(field_of([&] { simulate(too_many); }) == "torques: torques must have at most 2 pairs (one a sample), got 3");
}

TEST_CASE("results as columns and CSV") {
  const auto request = io::simulate_request_from_json(io::parse_document(R"({"torques": [[0.1, 0.2], [0.3, 0.4]]})"));
  const SimulationResult result = simulate(request);
  const json doc = io::result_to_json(result);
  CHECK(doc["samples"].size() == 17);
  CHECK(doc["samples"]["tau_left"][1] == 0.4);
  CHECK(doc["outcome"] == "completed");
  const std::string csv = io::samples_to_csv(result.samples);
  CHECK(csv.rfind("t,x,y,theta,v,omega,wheel_right,wheel_left,tau_right,tau_left,x_ref,y_ref,theta_ref,e_x,e_y,e_theta,cost\n0,0.2,0,", 0) == 0);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 3);
  CHECK(io::sample_to_json(result.samples[0])["x"] == 0.2);
}

TEST_CASE("controller.kind is read first and fixes the length and default box") {
  auto config = [](const char* text) { return io::config_from_json(io::parse_document(text)); };
  // The box comes before the kind in the document: still read as the kind's.
  const Config k = config(R"({"pso": {"lower": [0, 1, 0, 0, 0]}, "controller": {"kind": "kanayama"}})");
  CHECK(k.controller.kind == ControllerKind::kanayama);
  CHECK(k.pso.lower == Weights{0, 1, 0, 0, 0});
  CHECK(k.pso.upper == Weights{10, 20, 10, 5, 5});  // the kind's default
  const Config r = config(R"({"controller": {"kind": "ramsete"}})");
  CHECK(r.pso.lower == Weights{0, 0, 0, 0});
  CHECK(r.pso.upper == Weights{10, 1, 5, 5});
  CHECK(config("{}").pso.lower.size() == 17);

  auto error = [](const char* text) { return field_of([text] { io::config_from_json(io::parse_document(text)); }); };
  CHECK(error(R"({"controller": {"kind": "pid"}})") ==
        "controller.kind: controller.kind must be one of \"cdnc\", \"kanayama\", \"ramsete\", \"mpc\", got \"pid\"");
  CHECK(error(R"({"controller": {"kind": 3}})").rfind("controller.kind: controller.kind must be one of", 0) == 0);
  CHECK(error(R"({"controller": {"kind": "kanayama"}, "pso": {"upper": [1, 2, 3, 4]}})") ==
        "pso.upper: pso.upper must have 5 values for controller.kind kanayama, got 4");
  CHECK(error(R"({"controller": {"kind": "ramsete"}, "pso": {"lower": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}})") ==
        "pso.lower: pso.lower must have 4 values for controller.kind ramsete, got 20");
  CHECK(error(R"({"pso": {"lower": 1}})") == "pso.lower: pso.lower must be an array of 17 numbers for controller.kind cdnc, got a number");
  CHECK(error(R"({"scorecard": {"settle_time": -1}})") ==
        "scorecard.settle_time: scorecard.settle_time must be between 0 and 1000000, got -1");
  CHECK(error(R"({"scorecard": {"settle": 1}})").rfind("scorecard.settle: unknown field", 0) == 0);
}

TEST_CASE("config JSON carries the kind and the scorecard and round-trips for every kind") {
  for (ControllerKind kind : kControllerKinds) {
    CAPTURE(to_string(kind));
    Config c = default_config(kind);
    c.scorecard.settle_time = 12.5;
    const json doc = io::config_to_json(c);
    CHECK(doc["controller"]["kind"] == to_string(kind));
    CHECK(doc["pso"]["lower"].size() == static_cast<std::size_t>(parameter_count(kind)));
    CHECK(doc["scorecard"]["settle_time"] == 12.5);
    CHECK(io::config_to_json(io::config_from_json(doc)) == doc);
  }
}

TEST_CASE("simulate requests: weights of the kind's length, baselines default to their gains") {
  auto request = [](const char* text) { return io::simulate_request_from_json(io::parse_document(text)); };
  CHECK(field_of([&] { request(R"({"controller": {"kind": "kanayama"}, "weights": [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]})"); }) ==
        "weights: weights must have 5 values for controller.kind kanayama, got 17");
  CHECK(field_of([&] { request(R"({"weights": [1, 2, 3, 4], "controller": {"kind": "ramsete"}, "torques": [[0, 0]]})"); })
            .rfind("torques: give either", 0) == 0);
  const auto k = request(R"({"controller": {"kind": "kanayama"}})");
  REQUIRE(k.weights);
  CHECK(*k.weights == Weights{1, 4, 2, 2.5, 2.5});
  const auto r = request(R"({"controller": {"kind": "ramsete"}, "weights": [1, 0.5, 2, 2]})");
  CHECK(*r.weights == Weights{1, 0.5, 2, 2});
  const json doc = io::result_to_json(simulate(k));
  CHECK(doc["metrics"]["mse"] == doc["mse"]);
  for (const char* key : {"mse", "rms_position", "max_position", "rms_heading", "iae_position", "effort",
                          "saturated", "wheel_limited"}) {
    CAPTURE(key);
    CHECK(doc["metrics"][key].is_number());
  }
  CHECK(doc["metrics"].size() == 8);
}

TEST_CASE("the settled figures are null when no sample is settled") {
  const auto request = io::simulate_request_from_json(
      io::parse_document(R"({"controller": {"kind": "ramsete"}, "trajectory": {"duration": 4}})"));
  const json metrics = io::result_to_json(simulate(request))["metrics"];
  CHECK(metrics["rms_position"].is_null());
  CHECK(metrics["max_position"].is_null());
  CHECK(metrics["rms_heading"].is_null());
  CHECK(metrics["iae_position"].is_number());
}

TEST_CASE("compare configurations: one per kind, with the kind's box; per-kind fields refused") {
  const auto configs = io::compare_configs_from_json(io::parse_document(R"({"pso": {"seed": 4}, "tuning": {"mode": "offline"}})"));
  REQUIRE(configs.size() == 4);
  for (std::size_t i = 0; i < configs.size(); ++i) {
    CHECK(configs[i].controller.kind == kControllerKinds[i]);
    CHECK(configs[i].pso.seed == 4);
    CHECK(configs[i].tuning.mode == TuningMode::offline);
    CHECK(configs[i].pso.upper == controller_info(kControllerKinds[i]).upper);
  }
  auto error = [](const char* text) { return field_of([text] { io::compare_configs_from_json(io::parse_document(text)); }); };
  CHECK(error(R"({"weights": [1]})").rfind("weights: weights cannot be given to compare", 0) == 0);
  CHECK(error(R"({"pso": {"lower": [1]}})").rfind("pso.lower: pso.lower cannot be given to compare", 0) == 0);
  CHECK(error(R"({"pso": {"upper": [1]}})").rfind("pso.upper: pso.upper cannot be given to compare", 0) == 0);
  CHECK(error(R"({"controller": {"kind": "cdnc"}})").rfind("controller.kind: controller.kind cannot be given", 0) == 0);
  CHECK(error(R"({"pso": {"particles": 0}})").rfind("pso.particles:", 0) == 0);
}

TEST_CASE("the controller catalogue lists every kind with names, units, defaults and box") {
  const json doc = io::controllers_to_json()["controllers"];
  REQUIRE(doc.size() == 4);
  CHECK(doc[0]["kind"] == "cdnc");
  CHECK(doc[0]["defaults"].is_null());
  CHECK(doc[0]["parameters"].size() == 17);
  CHECK(doc[0]["parameters"][16] == "M2");
  CHECK(doc[1]["kind"] == "kanayama");
  CHECK(doc[1]["parameters"] == json{"k_x", "k_y", "k_theta", "k_v", "k_omega"});
  CHECK(doc[1]["units"][1] == "1/m²");
  CHECK(doc[1]["defaults"] == json{1, 4, 2, 2.5, 2.5});
  CHECK(doc[1]["upper"] == json{10, 20, 10, 5, 5});
  CHECK(doc[2]["parameters"] == json{"b", "zeta", "k_v", "k_omega"});
  CHECK(doc[2]["defaults"] == json{2, 0.7, 2.5, 2.5});
  CHECK(doc[2]["lower"] == json{0, 0, 0, 0});
  CHECK(doc[2]["upper"] == json{10, 1, 5, 5});
  CHECK(doc[3]["kind"] == "mpc");
  CHECK(doc[3]["parameters"] == json{"q_x", "q_y", "q_theta", "q_w", "q_T"});
  CHECK(doc[3]["units"] == json{"1/m²", "1/m²", "1/rad²", "s²/rad²", "1/m²"});
  CHECK(doc[3]["defaults"] == json{40, 20, 0, 1, 0});
  CHECK(doc[3]["lower"] == json{0, 0, 0, 0, 0});
  CHECK(doc[3]["upper"] == json{1000, 1000, 1000, 100, 10000});
}

namespace {

//! Doubles of every kind the formatter must lay out alike: each exponent range (fixed, "0.000…",
//! exponential with one to three exponent digits), integers, ±0, subnormals, the extremes, and
//! non-finite values; then random bit patterns.
std::vector<double> awkward_doubles() {
  std::vector<double> values = {0.0, -0.0, 1.0, -1.0, 0.1, 0.3, 1e-4, 1e-5, 1.5e-5, 9.999e-5,
                                1e15, 1e16, 1.2345678901234567e15, 123456789012345678.0, 1e21,
                                1e22, 1e100, 1e-100, 1.7976931348623157e308, 5e-324,
                                2.2250738585072014e-308, -2.5e-310, 0.30000000000000004,
                                4.35, 2.0 / 3.0, -1.472592106487793, 1e300, -1e-300,
                                std::numeric_limits<double>::infinity(),
                                -std::numeric_limits<double>::infinity(),
                                std::numeric_limits<double>::quiet_NaN()};
  std::uint64_t state = 0x9e3779b97f4a7c15ULL;  // splitmix64: fixed, so a failure repeats
  for (int i = 0; i < 20000; ++i) {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    double value = 0;
    std::memcpy(&value, &z, sizeof value);
    values.push_back(value);
    values.push_back(static_cast<double>(static_cast<std::int64_t>(z >> 20)) * 1e-6);  // plain ones
  }
  return values;
}

}  // namespace

TEST_CASE("event texts written directly are byte for byte what dump() of the JSON views writes") {
  const std::vector<double> values = awkward_doubles();
  SUBCASE("numbers") {
    for (double value : values) {
      CAPTURE(value);
      std::string text;
      io::append_number(text, value);
      CHECK(text == io::number_or_null(value).dump());
      CHECK(text == json(value).dump());  // what the views put in without number_or_null too
    }
  }
  SUBCASE("samples") {
    std::size_t next = 0;
    for (int n = 0; n < 1200; ++n) {
      Sample sample{};
      for (const SampleColumn& column : kSampleColumns) sample.*column.member = values[next++ % values.size()];
      std::string text = "kept|";  // appends, does not overwrite
      io::append_sample_json(text, sample);
      CAPTURE(n);
      CHECK(text == "kept|" + io::sample_to_json(sample).dump());
    }
  }
  SUBCASE("swarm records, online and offline, any weight count") {
    std::size_t next = 3;
    for (int n = 0; n < 1200; ++n) {
      SwarmRecord record;
      record.iteration = n % 7 == 0 ? -n : n * 1013;
      record.t = values[next++ % values.size()];
      record.best_fitness = values[next++ % values.size()];
      record.mean_fitness = values[next++ % values.size()];
      record.worst_fitness = values[next++ % values.size()];
      record.diversity = values[next++ % values.size()];
      record.best_weights = Weights(n % (kMaxWeights + 1));
      for (double& w : record.best_weights) w = values[next++ % values.size()];
      for (TuningMode mode : {TuningMode::online, TuningMode::offline}) {
        CAPTURE(n);
        CAPTURE(to_string(mode));
        std::string text;
        io::append_swarm_record_json(text, record, mode);
        CHECK(text == io::swarm_record_to_json(record, mode).dump());
      }
    }
  }
}

TEST_CASE("trajectory.kind waypoints: the fields, the default duration and a round trip") {
  const Config c = io::config_from_json(json::parse(
      R"({"trajectory": {"kind": "waypoints", "points": [[0, 0], [3, 4], [3, 5]], "speed": 0.5,
          "interpolation": "linear"}})"));
  CHECK(c.trajectory.kind == TrajectoryKind::waypoints);
  CHECK(c.trajectory.waypoints.points.size() == 3);
  CHECK(c.trajectory.duration == doctest::Approx(12.0));  // (5 + 1) m / 0.5 m/s: the last knot
  CHECK(!c.trajectory.waypoints.times);
  const json doc = io::config_to_json(c);
  CHECK(!doc["trajectory"].contains("radius"));
  CHECK(doc["trajectory"]["times"].is_null());
  const Config back = io::config_from_json(doc);
  CHECK(io::config_to_json(back) == doc);
  CHECK(back.trajectory.duration == c.trajectory.duration);

  const Config timed = io::config_from_json(json::parse(
      R"({"trajectory": {"kind": "waypoints", "points": [[0, 0], [1, 0], [1, 1]], "times": [0, 2, 7],
          "duration": 9}})"));
  CHECK(timed.trajectory.duration == 9);  // given: longer than t_end rests at the last point
  CHECK(*timed.trajectory.waypoints.times == std::vector<double>{0, 2, 7});
  CHECK(io::config_from_json(io::config_to_json(timed)).trajectory.waypoints.times == timed.trajectory.waypoints.times);
  // The paper's document is as before: radius, amplitude and period, no waypoint field.
  const json paper = io::config_to_json(Config{});
  CHECK(paper["trajectory"] == json::parse(R"({"kind": "paper", "duration": 120.0, "radius": 1.0,
                                               "amplitude": 1.0, "period": 60.0})"));
}

TEST_CASE("waypoint fields: each refusal names the field and, for a point or a time, its index") {
  const auto error = [](const char* trajectory) {
    return field_of([&] { io::config_from_json(json::parse(std::string(R"({"trajectory": )") + trajectory + "}")); });
  };
  CHECK(error(R"({"kind": "waypoints"})").starts_with("trajectory.points: trajectory.points must have 2 to 10000 points, got 0"));
  CHECK(error(R"({"kind": "waypoints", "points": [[0, 0], [1, 0], [1, 0]]})")
            .starts_with("trajectory.points[2]: trajectory.points[2] must be at least 1e-9 m from trajectory.points[1]"));
  CHECK(error(R"({"kind": "waypoints", "points": [[0, 0], [1, "a"]]})").starts_with("trajectory.points[1][1]: "));
  CHECK(error(R"({"kind": "waypoints", "points": [[0, 0], [1]]})").starts_with("trajectory.points[1]: "));
  CHECK(error(R"({"kind": "waypoints", "points": [[0, 0], [2e6, 0]]})").starts_with("trajectory.points[1]: "));
  CHECK(error(R"({"kind": "waypoints", "points": [[0, 0], [1, 0], [2, 0]], "times": [0, 3, 2]})")
            .starts_with("trajectory.times[2]: trajectory.times[2] must be greater than trajectory.times[1] (3), got 2"));
  CHECK(error(R"({"kind": "waypoints", "points": [[0, 0], [1, 0]], "times": [0]})").starts_with("trajectory.times: "));
  CHECK(error(R"({"kind": "waypoints", "points": [[0, 0], [1, 0]], "times": "soon"})").starts_with("trajectory.times: "));
  CHECK(error(R"({"kind": "waypoints", "points": [[0, 0], [1, 0]], "speed": 0})").starts_with("trajectory.speed: "));
  CHECK(error(R"({"kind": "waypoints", "points": [[0, 0], [1, 0]], "interpolation": "spline"})")
            .starts_with(R"(trajectory.interpolation: trajectory.interpolation must be "cubic" or "linear")"));
  CHECK(error(R"({"kind": "waypoints", "points": [[0, 0], [1, 0]], "closed": 1})").starts_with("trajectory.closed: "));
  CHECK(error(R"({"kind": "waypoints", "points": [[0, 0], [1, 0]], "closed": true})")
            .starts_with("trajectory.points: trajectory.points must have 3 to 10000 points with trajectory.closed"));
  for (const char* other : {"radius", "amplitude", "period"}) {
    CHECK(error((std::string(R"({"kind": "waypoints", "points": [[0, 0], [1, 0]], ")") + other + R"(": 2})").c_str())
              .starts_with(std::string("trajectory.") + other + ": trajectory." + other +
                           R"( is not a field of trajectory.kind "waypoints")"));
  }
  for (const char* own : {R"("points": [[0, 0], [1, 0]])", R"("times": null)", R"("speed": 1)",
                          R"("interpolation": "linear")", R"("closed": false)"}) {
    const std::string name = std::string(own).substr(1, std::string(own).find('"', 1) - 1);
    CHECK(error((std::string(R"({"kind": "circle", )") + own + "}").c_str())
              .starts_with("trajectory." + name + ": trajectory." + name + R"( is not a field of trajectory.kind "circle")"));
  }
  // The kind may come after its fields: the check is validate()'s, once the document is read.
  CHECK(error(R"({"points": [[0, 0], [1, 0]], "kind": "waypoints"})") == "(accepted)");
  CHECK(error(R"({"duration": 2e6, "kind": "waypoints", "points": [[0, 0], [1, 0]]})").starts_with("trajectory.duration: "));
}

TEST_CASE("a waypoint run: the spline's reference, its warnings in the result") {
  Config c = io::config_from_json(json::parse(
      R"({"trajectory": {"kind": "waypoints", "points": [[0, 0], [1, 0], [1, 1]], "times": [0, 1, 2], "duration": 3},
          "controller": {"kind": "kanayama"}})"));
  const RunGrid grid = make_run_grid(c, 4);
  std::vector<double> x, y;
  WaypointSpline(c.trajectory.waypoints).sample(c.sample_time, grid.reference.size() + 2, x, y);
  const Reference expected = reference_from_positions(x, y, c.robot, c.sample_time, grid.reference.size());
  CHECK(grid.reference.x == expected.x);
  CHECK(grid.reference.theta == expected.theta);
  CHECK(grid.reference.wheel_left == expected.wheel_left);
  // 1 m in 1 s with a right-angle turn: more than 13.33 rad/s on a wheel.
  REQUIRE(!grid.warnings.empty());
  CHECK(grid.warnings.front().field == "trajectory");
  const SimulationResult result = simulate(c, *controller_info(ControllerKind::kanayama).defaults);
  CHECK(result.warnings == grid.warnings);
  CHECK(io::result_to_json(result)["warnings"][0]["message"].get<std::string>().find("robot.max_wheel_speed is 13.33") !=
        std::string::npos);
  CHECK(io::result_to_json(simulate(Config{}, Weights(17)))["warnings"] == json::array());
}

TEST_CASE("a waypoint document's invalid fields are all named at once") {
  try {
    io::config_from_json(json::parse(
        R"({"trajectory": {"kind": "waypoints", "radius": 2, "points": [[0, 0], [0, 0]]}, "pso": {"particles": 0}})"));
    FAIL("accepted");
  } catch (const ConfigError& e) {
    std::vector<std::string> fields;
    for (const FieldError& f : e.errors()) fields.push_back(f.field);
    CAPTURE(fields);
    // No trajectory.duration: the invalid path's default duration is no number of the user's.
    CHECK(fields == std::vector<std::string>{"trajectory.radius", "trajectory.points[1]", "pso.particles"});
  }
  try {
    io::config_from_json(json::parse(R"({"trajectory": {"kind": "waypoints", "points": [[0, 0], [1, "x"]]}})"));
    FAIL("accepted");
  } catch (const ConfigError& e) {
    // The value that could not be read stands for its array: no "must have 2 to 10000 points".
    REQUIRE(e.errors().size() == 1);
    CHECK(e.errors()[0].field == "trajectory.points[1][1]");
  }
}
