// What the product prints, as JSON and CSV: samples, PSO iterations, swarm records, metrics,
// MPC plans, warnings, path previews, the controller catalogue and the documents `simulate`,
// `tune` and `compare` print. Configurations are read and written in json.cpp.
#include "cdnc/io/json.hpp"
#include "json_read.hpp"
#include "cdnc/io/text.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <map>

namespace cdnc::io {
namespace {

//! A CSV cell: the shortest text that reads back as the same double.
std::string format_number(double value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return ec == std::errc() ? std::string(buffer, end) : std::string("nan");
}

}  // namespace

json sample_to_json(const Sample& sample, PlantColumns extra) {
  json row = json::object();
  for (const SampleColumn& column : sample_columns(extra)) {
    row[std::string(column.name)] = number_or_null(sample.*column.member);
  }
  return row;
}

json samples_to_json(const std::vector<Sample>& samples, PlantColumns extra) {
  json columns = json::object();
  for (const SampleColumn& column : sample_columns(extra)) {
    json values = json::array();
    for (const Sample& sample : samples) values.push_back(number_or_null(sample.*column.member));
    columns[std::string(column.name)] = std::move(values);
  }
  return columns;
}

json iterations_to_json(const std::vector<IterationRecord>& iterations) {
  json index = json::array();
  json best = json::array();
  for (const IterationRecord& record : iterations) {
    index.push_back(record.iteration);
    best.push_back(number_or_null(record.best_mse));
  }
  return {{"iteration", std::move(index)}, {"best_mse", std::move(best)}};
}


json swarm_record_to_json(const SwarmRecord& record, TuningMode mode) {
  json doc = json::object();
  if (mode == TuningMode::online) {
    doc["t"] = record.t;
  } else {
    doc["iteration"] = record.iteration;
  }
  doc["best_fitness"] = number_or_null(record.best_fitness);
  doc["mean_fitness"] = number_or_null(record.mean_fitness);
  doc["worst_fitness"] = number_or_null(record.worst_fitness);
  doc["diversity"] = number_or_null(record.diversity);
  doc["best_weights"] = weights_to_json(record.best_weights);
  return doc;
}

json swarm_to_json(const std::vector<SwarmRecord>& records, TuningMode mode) {
  json index = json::array(), best = json::array(), mean = json::array(), worst = json::array(),
       diversity = json::array(), weights = json::array();
  for (const SwarmRecord& record : records) {
    if (mode == TuningMode::online) {
      index.push_back(record.t);
    } else {
      index.push_back(record.iteration);
    }
    best.push_back(number_or_null(record.best_fitness));
    mean.push_back(number_or_null(record.mean_fitness));
    worst.push_back(number_or_null(record.worst_fitness));
    diversity.push_back(number_or_null(record.diversity));
    weights.push_back(weights_to_json(record.best_weights));
  }
  json doc = json::object();
  doc[mode == TuningMode::online ? "t" : "iteration"] = std::move(index);
  doc["best_fitness"] = std::move(best);
  doc["mean_fitness"] = std::move(mean);
  doc["worst_fitness"] = std::move(worst);
  doc["diversity"] = std::move(diversity);
  doc["best_weights"] = std::move(weights);
  return doc;
}

json metrics_to_json(const Metrics& m) {
  auto settled = [](const std::optional<double>& value) { return value ? number_or_null(*value) : json(nullptr); };
  return {{"mse", number_or_null(m.mse)},
          {"rms_position", settled(m.rms_position)},
          {"max_position", settled(m.max_position)},
          {"rms_heading", settled(m.rms_heading)},
          {"iae_position", number_or_null(m.iae_position)},
          {"effort", number_or_null(m.effort)},
          {"saturated", number_or_null(m.saturated)},
          {"wheel_limited", number_or_null(m.wheel_limited)}};
}

json path_to_json(const std::vector<PlanPoint>& path) {
  json points = json::array();
  for (const PlanPoint& p : path) points.push_back({number_or_null(p.x), number_or_null(p.y)});
  return points;
}

json plan_to_json(const MpcPlan& plan) {
  json torques = json::array();
  for (const Torques& u : plan.torques) torques.push_back({number_or_null(u.right), number_or_null(u.left)});
  return {{"t", plan.t},
          {"objective", number_or_null(plan.objective)},
          {"iterations", plan.iterations},
          {"torques", std::move(torques)},
          {"path", path_to_json(plan.path)}};
}

namespace {

json plans_to_json(const std::vector<MpcPlan>& plans) {
  json list = json::array();
  for (const MpcPlan& plan : plans) list.push_back(plan_to_json(plan));
  return list;
}

}  // namespace

json result_to_json(const SimulationResult& result) {
  json doc = {{"samples", samples_to_json(result.samples, result.columns)},
              {"mse", number_or_null(result.mse)},
              {"metrics", metrics_to_json(result.metrics)},
              {"outcome", to_string(result.outcome)},
              {"warnings", warnings_to_json(result.warnings)}};
  if (!result.plans.empty()) doc["plans"] = plans_to_json(result.plans);
  return doc;
}

json result_to_json(const SimulateRequest& request, const SimulationResult& result) {
  json doc = result_to_json(result);
  doc["weights"] = request.weights ? weights_to_json(*request.weights) : json(nullptr);
  return doc;
}

json result_to_json(const TuningResult& result) {
  json doc = {{"kind", to_string(result.kind)},
              {"samples", samples_to_json(result.samples, result.columns)},
              {"iterations", iterations_to_json(result.iterations)},
              {"swarm", swarm_to_json(result.swarm, result.mode)},
              {"weights", weights_to_json(result.weights)},
              {"mse", number_or_null(result.mse)},
              {"metrics", metrics_to_json(result.metrics)},
              {"outcome", to_string(result.outcome)},
              {"warnings", warnings_to_json(result.warnings)}};
  if (!result.plans.empty()) doc["plans"] = plans_to_json(result.plans);
  // The budget spent, for the optimisers beside the swarm (a PSO result stays byte for byte
  // what it was: `cdnc optimizers` reports PSO's evaluations too).
  if (result.optimizer != OptimizerKind::pso) {
    doc["optimizer"] = to_string(result.optimizer);
    doc["evaluations"] = result.evaluations;
    json spent = json::array();
    for (const IterationRecord& record : result.iterations) spent.push_back(record.evaluations);
    doc["iterations"]["evaluations"] = std::move(spent);
  }
  if (!result.predictions.empty() && result.prediction_horizon > 0) {
    json list = json::array();
    const std::size_t h = static_cast<std::size_t>(result.prediction_horizon);
    for (std::size_t first = 0; first + h <= result.predictions.size(); first += h) {
      list.push_back(path_to_json({result.predictions.begin() + first, result.predictions.begin() + first + h}));
    }
    doc["predictions"] = std::move(list);
  }
  return doc;
}

std::string samples_to_csv(const std::vector<Sample>& samples, PlantColumns extra) {
  const std::vector<SampleColumn> columns = sample_columns(extra);
  std::string csv;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    csv += (i ? "," : "");
    csv += columns[i].name;
  }
  csv += "\n";
  for (const Sample& sample : samples) {
    for (std::size_t i = 0; i < columns.size(); ++i) {
      csv += (i ? "," : "");
      csv += format_number(sample.*columns[i].member);
    }
    csv += "\n";
  }
  return csv;
}


json warnings_to_json(const std::vector<Warning>& warnings) {
  json list = json::array();
  for (const Warning& w : warnings) list.push_back({{"field", w.field}, {"message", w.message}});
  return list;
}

json reference_to_json(const Reference& ref, double sample_time, int samples) {
  const int n = std::min(samples, ref.size());
  json t = json::array();
  for (int k = 0; k < n; ++k) t.push_back(k * sample_time);
  const auto column = [n](const std::vector<double>& values) {
    json out = json::array();
    for (int k = 0; k < n; ++k) out.push_back(number_or_null(values[k]));
    return out;
  };
  return {{"t", std::move(t)},
          {"x_ref", column(ref.x)},
          {"y_ref", column(ref.y)},
          {"theta_ref", column(ref.theta)},
          {"v_ref", column(ref.v)},
          {"omega_ref", column(ref.omega)},
          {"wheel_right_ref", column(ref.wheel_right)},
          {"wheel_left_ref", column(ref.wheel_left)}};
}

json path_preview_to_json(const Config& config) {
  const int samples = sample_count(config);
  const Reference ref = make_reference(config.trajectory, config.robot, config.sample_time, samples);
  return {{"samples", reference_to_json(ref, config.sample_time, samples)},
          {"duration", config.trajectory.duration},
          {"sample_time", config.sample_time},
          {"warnings", warnings_to_json(feasibility_warnings(ref, config.robot, config.sample_time, samples))}};
}

json compare_entry_to_json(const TuningResult& result) {
  return {{"kind", to_string(result.kind)},
          {"weights", weights_to_json(result.weights)},
          {"mse", number_or_null(result.mse)},
          {"metrics", metrics_to_json(result.metrics)},
          {"outcome", to_string(result.outcome)}};
}

json controllers_to_json() {
  json list = json::array();
  for (ControllerKind kind : kControllerKinds) {
    const ControllerInfo& info = controller_info(kind);
    json names = json::array(), units = json::array();
    for (auto name : info.parameters) names.push_back(std::string(name));
    for (auto unit : info.units) units.push_back(std::string(unit));
    list.push_back({{"kind", to_string(kind)},
                    {"parameters", std::move(names)},
                    {"units", std::move(units)},
                    {"defaults", info.defaults ? weights_to_json(*info.defaults) : json(nullptr)},
                    {"lower", weights_to_json(info.lower)},
                    {"upper", weights_to_json(info.upper)}});
  }
  return {{"controllers", std::move(list)}};
}

}  // namespace cdnc::io
