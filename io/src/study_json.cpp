#include "cdnc/io/study_json.hpp"
#include "json_read.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cdnc/io/integer.hpp"
#include "cdnc/io/json.hpp"

namespace cdnc::io {
namespace {

using detail::read_double;
using detail::type_name;
using detail::wrong_type;

using ordered = nlohmann::ordered_json;

std::string indexed(const std::string& name, std::size_t i) { return name + "[" + std::to_string(i) + "]"; }

std::string field_list() {
  std::string list;
  for (StudyField f : kStudyFields) list += std::string(list.empty() ? "" : ", ") + to_string(f);
  return list;
}

std::string metric_list() {
  std::string list;
  for (auto name : kMetricNames) list += std::string(list.empty() ? "" : ", ") + std::string(name);
  return list;
}

Variation read_variation(const json& v, std::size_t i) {
  const std::string where = indexed("variations", i);
  if (!v.is_object()) wrong_type(where, "an object {\"field\", \"uniform\" | \"normal\" | \"choice\"}", v);
  Variation variation;
  const std::string field_key = where + ".field";
  if (!v.contains("field")) throw ConfigError(field_key, field_key + " is missing: one of " + field_list());
  if (!v["field"].is_string()) wrong_type(field_key, "a string", v["field"]);
  const auto field = study_field_from_string(v["field"].get<std::string>());
  if (!field) {
    throw ConfigError(field_key, field_key + " must be one of " + field_list() + ", got \"" +
                                     v["field"].get<std::string>() + "\"");
  }
  variation.field = *field;
  int kinds = 0;
  for (const auto& [key, value] : v.items()) {
    if (key == "field") continue;
    const std::string f = where + "." + key;
    if (key == "uniform") {
      variation.distribution = Distribution::uniform;
    } else if (key == "normal") {
      variation.distribution = Distribution::normal;
    } else if (key == "choice") {
      variation.distribution = Distribution::choice;
    } else {
      throw ConfigError(f, f + " is not a field: a variation has \"field\" and one of \"uniform\", "
                               "\"normal\", \"choice\"");
    }
    ++kinds;
    if (!value.is_array()) wrong_type(f, "an array of numbers", value);
    for (std::size_t j = 0; j < value.size(); ++j) variation.parameters.push_back(read_double(value[j], indexed(f, j)));
  }
  if (kinds != 1) {
    throw ConfigError(where, where + " must have exactly one of \"uniform\", \"normal\", \"choice\", got " +
                                 std::to_string(kinds));
  }
  return variation;
}

//! The base configuration and its parameters; errors are renamed `base.…`.
void read_base(const json& base, Study& study, bool weights_optional) {
  if (!base.is_object()) wrong_type("base", "an object (a configuration with \"weights\")", base);
  try {
    if (base.contains("torques")) {
      throw ConfigError("torques", "torques cannot be given to a study: it needs a controller with weights");
    }
    if (!base.contains("weights")) {
      study.base = config_from_json(base, {"weights"});
      const ControllerKind kind = study.base.controller.kind;
      if (const auto& defaults = controller_info(kind).defaults) {
        study.weights = *defaults;
      } else if (!weights_optional) {
        throw ConfigError("weights", "weights is missing: a study of controller.kind " + std::string(to_string(kind)) +
                                         " needs its " + std::to_string(parameter_count(kind)) +
                                         " weights (or \"tune\": true)");
      }
      return;
    }
    const SimulateRequest request = simulate_request_from_json(base);
    study.base = request.config;
    study.weights = *request.weights;
  } catch (const ConfigError& e) {
    // Messages start with their field ("weights is missing"): prefix it, else the field apart.
    std::vector<FieldError> errors;
    for (const FieldError& f : e.errors()) {
      const bool leads = !f.field.empty() && f.message.rfind(f.field, 0) == 0;
      errors.push_back({f.field.empty() ? "base" : "base." + f.field, leads ? "base." + f.message : "base: " + f.message});
    }
    throw ConfigError(std::move(errors));
  }
}

}  // namespace

Study study_from_json(const json& doc, const std::vector<std::string>& extra_keys, bool base_optional) {
  static const std::vector<std::string> known = {"base", "trials", "seed", "variations", "failure", "tune"};
  for (const auto& [key, value] : doc.items()) {
    if (std::find(known.begin(), known.end(), key) == known.end() &&
        std::find(extra_keys.begin(), extra_keys.end(), key) == extra_keys.end()) {
      std::string fields = "base, trials, seed, variations, failure, tune";
      for (const auto& extra : extra_keys) fields += ", " + extra;
      throw ConfigError(key, key + " is not a field of a study (" + fields + ")");
    }
  }
  Study study;
  if (doc.contains("tune")) {
    if (!doc["tune"].is_boolean()) wrong_type("tune", "true or false", doc["tune"]);
    study.tune = doc["tune"].get<bool>();
  }
  if (doc.contains("base")) {
    read_base(doc["base"], study, study.tune);
  } else if (!base_optional) {
    throw ConfigError("base", "base is missing: a configuration with \"weights\"");
  }
  if (doc.contains("trials")) {
    // Beyond the cap by one, so that validate() says the range.
    study.trials = static_cast<int>(
        std::clamp<std::int64_t>(read_integer(doc["trials"], "trials", -kMaxExactInteger, kMaxExactInteger),
                                 std::numeric_limits<int>::min(), kMaxStudyTrials + 1));
  }
  if (doc.contains("seed")) {
    study.seed = static_cast<std::uint64_t>(read_integer(doc["seed"], "seed", 0, kMaxExactInteger));
  }
  if (doc.contains("variations")) {
    const json& vs = doc["variations"];
    if (!vs.is_array()) wrong_type("variations", "an array", vs);
    for (std::size_t i = 0; i < vs.size(); ++i) study.variations.push_back(read_variation(vs[i], i));
  }
  if (doc.contains("failure")) {
    const json& fs = doc["failure"];
    if (!fs.is_object()) wrong_type("failure", "an object {metric: upper limit}", fs);
    for (const auto& [key, value] : fs.items()) {
      const int metric = metric_index(key);
      const std::string f = "failure." + key;
      if (metric < 0) throw ConfigError(f, f + ": " + key + " is not a metric (" + metric_list() + ")");
      study.failure.push_back({metric, read_double(value, f)});
    }
  }
  if (doc.contains("base") || !base_optional) validate(study);
  return study;
}

static const char* distribution_name(Distribution distribution) {
  switch (distribution) {
    case Distribution::uniform: return "uniform";
    case Distribution::normal: return "normal";
    case Distribution::choice: return "choice";
  }
  return "uniform";
}

ordered study_to_json(const Study& study) {
  ordered base = ordered::parse(config_to_json(study.base).dump());
  // A tuned study of a kind without default weights has none (its trials tune their own).
  if (study.weights.size() > 0) base["weights"] = ordered::parse(weights_to_json(study.weights).dump());
  ordered variations = ordered::array();
  for (const Variation& v : study.variations) {
    ordered entry = ordered::object();
    entry["field"] = to_string(v.field);
    entry[distribution_name(v.distribution)] = v.parameters;
    variations.push_back(std::move(entry));
  }
  ordered failure = ordered::object();
  for (const FailureLimit& f : study.failure) failure[std::string(kMetricNames[f.metric])] = f.limit;
  ordered doc = ordered::object();
  doc["base"] = std::move(base);
  doc["trials"] = study.trials;
  doc["seed"] = study.seed;
  doc["variations"] = std::move(variations);
  doc["failure"] = std::move(failure);
  doc["tune"] = study.tune;
  return doc;
}

ordered trial_to_json(const Study& study, const TrialResult& trial) {
  ordered values = ordered::object();
  for (std::size_t i = 0; i < study.variations.size() && i < trial.values.size(); ++i) {
    values[to_string(study.variations[i].field)] = trial.values[i];
  }
  ordered metrics = ordered::object();
  for (std::size_t m = 0; m < kMetricNames.size(); ++m) {
    const auto value = metric_value(trial.metrics, static_cast<int>(m));
    metrics[std::string(kMetricNames[m])] = value ? ordered(*value) : ordered(nullptr);
  }
  ordered line = ordered::object();
  line["trial"] = trial.trial;
  line["values"] = std::move(values);
  line["outcome"] = to_string(trial.outcome);
  line["failed"] = trial.failed;
  line["metrics"] = std::move(metrics);
  return line;
}

std::string trial_line(const Study& study, const TrialResult& trial) { return trial_to_json(study, trial).dump(); }

json path_to_json(const std::vector<PathPoint>& path) {
  json points = json::array();
  for (const PathPoint& p : path) points.push_back({number_or_null(p.x), number_or_null(p.y)});
  return points;
}

TrialRecord trial_record_from_json(const ordered& line, std::vector<std::string>& fields, int line_number) {
  const std::string where = "line " + std::to_string(line_number);
  auto fail = [&](const std::string& what) -> void { throw ConfigError(where, where + ": " + what); };
  if (!line.is_object()) fail("a trial line must be a JSON object");
  TrialRecord record;
  if (!line.contains("trial")) fail("\"trial\" is missing");
  try {
    record.trial = static_cast<int>(read_integer(line["trial"], "trial", 0, kMaxStudyTrials - 1));
  } catch (const ConfigError& e) {
    fail(e.what());
  }
  if (!line.contains("failed") || !line["failed"].is_boolean()) fail("\"failed\" must be true or false");
  record.failed = line["failed"].get<bool>();
  if (!line.contains("values") || !line["values"].is_object()) fail("\"values\" must be an object");
  std::vector<std::string> names;
  for (const auto& [key, value] : line["values"].items()) {
    if (!value.is_number()) fail("values." + key + " must be a number");
    names.push_back(key);
    record.values.push_back(value.get<double>());
  }
  if (line_number == 1) {
    fields = names;
  } else if (names != fields) {
    fail("its varied fields differ from line 1's (lines of different studies?)");
  }
  if (!line.contains("metrics") || !line["metrics"].is_object()) fail("\"metrics\" must be an object");
  for (std::size_t m = 0; m < kMetricNames.size(); ++m) {
    const std::string name(kMetricNames[m]);
    if (!line["metrics"].contains(name)) fail("metrics." + name + " is missing");
    const auto& value = line["metrics"][name];
    if (value.is_number()) {
      record.metrics[m] = value.get<double>();
    } else if (!value.is_null()) {
      fail("metrics." + name + " must be a number or null");
    }
  }
  return record;
}

std::vector<TrialRecord> trial_records_from_lines(std::string_view text, std::vector<std::string>& fields) {
  std::vector<TrialRecord> records;
  int number = 0;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view raw = text.substr(start, end - start);
    start = end + 1;
    if (raw.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    ++number;
    ordered line;
    try {
      line = ordered::parse(raw);
    } catch (const ordered::exception& e) {
      const std::string where = "line " + std::to_string(number);
      throw ConfigError(where, where + ": malformed JSON: " + e.what());
    }
    records.push_back(trial_record_from_json(line, fields, number));
  }
  return records;
}

ordered summary_to_json(const StudySummary& summary) {
  ordered metrics = ordered::object();
  for (std::size_t m = 0; m < kMetricNames.size(); ++m) {
    const MetricSummary& s = summary.metrics[m];
    const std::string name(kMetricNames[m]);
    if (s.count == 0) {
      metrics[name] = nullptr;
      continue;
    }
    ordered entry = ordered::object();
    entry["count"] = s.count;
    entry["mean"] = s.mean;
    entry["sd"] = s.sd;
    entry["min"] = s.min;
    entry["p5"] = s.p5;
    entry["p50"] = s.p50;
    entry["p95"] = s.p95;
    entry["max"] = s.max;
    metrics[name] = std::move(entry);
  }
  ordered sensitivity = ordered::object();
  for (std::size_t f = 0; f < summary.fields.size(); ++f) {
    ordered row = ordered::object();
    for (std::size_t m = 0; m < kMetricNames.size(); ++m) {
      const auto& rho = summary.spearman[f][m];
      row[std::string(kMetricNames[m])] = rho ? ordered(*rho) : ordered(nullptr);
    }
    sensitivity[summary.fields[f]] = std::move(row);
  }
  ordered doc = ordered::object();
  doc["trials"] = summary.trials;
  doc["failed"] = summary.failed;
  doc["metrics"] = std::move(metrics);
  doc["sensitivity"] = std::move(sensitivity);
  return doc;
}

}  // namespace cdnc::io
