#include <doctest/doctest.h>

#include "cdnc/io/json.hpp"
#include "cdnc/io/study_json.hpp"

using namespace cdnc;
using nlohmann::json;

namespace {

json good_document() {
  return json::parse(R"({
    "base": {"controller": {"kind": "kanayama"}, "trajectory": {"duration": 8},
             "weights": [1, 4, 2, 2.5, 2.5]},
    "trials": 5, "seed": 3,
    "variations": [{"field": "robot.mass", "uniform": [7, 13]},
                   {"field": "initial_pose.x", "normal": [0.2, 0.1]},
                   {"field": "disturbance.amplitude", "choice": [0, 0.05]}],
    "failure": {"rms_position": 0.5}
  })");
}

std::pair<std::string, std::string> error_of(const json& doc) {
  try {
    io::study_from_json(doc);
  } catch (const ConfigError& e) {
    return {e.field(), e.what()};
  }
  return {"", ""};
}

}  // namespace

TEST_CASE("a study document is read into the study") {
  const Study s = io::study_from_json(good_document());
  CHECK(s.base.controller.kind == ControllerKind::kanayama);
  CHECK(s.base.trajectory.duration == 8);
  CHECK(s.weights == Weights{1, 4, 2, 2.5, 2.5});
  CHECK(s.trials == 5);
  CHECK(s.seed == 3);
  REQUIRE(s.variations.size() == 3);
  CHECK(s.variations[1].field == StudyField::initial_pose_x);
  CHECK(s.variations[1].distribution == Distribution::normal);
  CHECK(s.variations[2].parameters == std::vector<double>{0, 0.05});
  REQUIRE(s.failure.size() == 1);
  CHECK(s.failure[0].metric == metric_index("rms_position"));
  CHECK(!s.tune);
  // A baseline without weights takes its textbook gains.
  json doc = good_document();
  doc["base"].erase("weights");
  CHECK(io::study_from_json(doc).weights == *controller_info(ControllerKind::kanayama).defaults);
}

TEST_CASE("a bad study document names the field") {
  auto with = [](const char* pointer, json value) {
    json doc = good_document();
    doc[json::json_pointer(pointer)] = std::move(value);
    return error_of(doc);
  };
  CHECK(with("/variations/2/field", "robot.wheel_radius").first == "variations[2].field");
  CHECK(with("/variations/2/field", "robot.wheel_radius").second.find("must be one of robot.mass, robot.inertia") !=
        std::string::npos);
  CHECK(with("/variations/1/field", 3).first == "variations[1].field");
  CHECK(with("/variations/0/uniform", json::array({1})).first == "variations[0].uniform");
  CHECK(with("/variations/0/uniform/1", "x").first == "variations[0].uniform[1]");
  CHECK(with("/variations/0/lognormal", json::array({1, 2})).first == "variations[0].lognormal");
  CHECK(with("/variations/0/normal", json::array({1, 2})).first == "variations[0]");  // two kinds
  CHECK(with("/trials", 0).second == "trials must be between 1 and 100000, got 0");
  CHECK(with("/trials", 100001).first == "trials");
  CHECK(with("/trials", 2.5).first == "trials");
  CHECK(with("/seed", -1).first == "seed");
  CHECK(with("/tune", "yes").first == "tune");
  CHECK(with("/failure/speed", 1).first == "failure.speed");
  CHECK(with("/failure/mse", "high").first == "failure.mse");
  CHECK(with("/base/pso/particles", 0).first == "base.pso.particles");
  CHECK(with("/base/weights", json::array({1, 2})).second ==
        "base.weights must have 5 values for controller.kind kanayama, got 2");
  CHECK(with("/base/torques", json::array()).first == "base.torques");
  CHECK(with("/extra", 1).first == "extra");
  json doc = good_document();
  doc.erase("base");
  CHECK(error_of(doc).first == "base");
  doc = good_document();
  doc["base"]["controller"]["kind"] = "cdnc";
  doc["base"].erase("weights");
  CHECK(error_of(doc).first == "base.weights");  // the CDNC has no default weights
  CHECK(error_of(doc).second ==
        "base.weights is missing: a study of controller.kind cdnc needs its 17 weights (or \"tune\": true)");
  doc["tune"] = true;
  CHECK(error_of(doc).first.empty());  // a tuned study needs none
}

TEST_CASE("trial lines read back into the same records") {
  const Study study = io::study_from_json(good_document());
  std::string text;
  std::vector<TrialResult> trials;
  run_study(study, {.threads = 2}, [&](const TrialResult& t) {
    trials.push_back(t);
    text += io::trial_line(study, t) + "\n";
  });
  REQUIRE(trials.size() == 5);
  const json first = json::parse(text.substr(0, text.find('\n')));
  CHECK(first["trial"] == 0);
  CHECK(first["values"].size() == 3);
  CHECK(first["metrics"].size() == 8);
  CHECK(text.substr(0, 30) == R"({"trial":0,"values":{"robot.ma)");
  std::vector<std::string> fields;
  const auto records = io::trial_records_from_lines(text + "\n\n", fields);
  CHECK(fields == std::vector<std::string>{"robot.mass", "initial_pose.x", "disturbance.amplitude"});
  REQUIRE(records.size() == 5);
  for (std::size_t i = 0; i < records.size(); ++i) {
    CHECK(records[i].values == trials[i].values);
    CHECK(*records[i].metrics[0] == trials[i].metrics.mse);
    CHECK(records[i].failed == trials[i].failed);
  }
  const json summary = io::summary_to_json(summarize(fields, records));
  CHECK(summary["trials"] == 5);
  CHECK(summary["metrics"]["mse"]["count"] == 5);
  CHECK(summary["sensitivity"]["robot.mass"].contains("mse"));
}

TEST_CASE("a bad trial line names its line") {
  std::vector<std::string> fields;
  auto error = [&](const std::string& text) {
    try {
      io::trial_records_from_lines(text, fields);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string good =
      R"({"trial":0,"values":{"robot.mass":1},"outcome":"completed","failed":false,"metrics":{"mse":1,"rms_position":null,"max_position":null,"rms_heading":null,"iae_position":0,"effort":0,"saturated":0,"wheel_limited":0}})";
  CHECK(error(good + "\n").empty());
  CHECK(error(good + "\n{not json\n").rfind("line 2: malformed JSON", 0) == 0);
  CHECK(error(good + "\n" + R"({"trial":1})").rfind("line 2:", 0) == 0);
  std::string other = good;
  other.replace(other.find("robot.mass"), 10, "robot.inertia");
  CHECK(error(good + "\n" + other).find("differ from line 1") != std::string::npos);
}
