#include "cdnc/io/json.hpp"
#include "json_read.hpp"
#include "cdnc/io/integer.hpp"
#include "cdnc/io/text.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <map>

namespace cdnc::io {
namespace {

using detail::read_double;
using detail::type_name;
using detail::wrong_type;

using FieldReader = std::function<void(const json& value, const std::string& field)>;
using FieldTable = std::map<std::string, FieldReader, std::less<>>;

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

//! The one integer rule (integer.hpp), within `lo`/`hi` (validate() states a narrower range
//! where there is one).
long long read_integer(const json& value, const std::string& field, double lo, double hi) {
  return io::read_integer(value, field, static_cast<std::int64_t>(lo), static_cast<std::int64_t>(hi));
}

int read_int(const json& value, const std::string& field) {
  return static_cast<int>(read_integer(value, field, -2147483648.0, 2147483647.0));
}

template <std::size_t N>
std::array<double, N> read_numbers(const json& value, const std::string& field) {
  if (!value.is_array() || value.size() != N) {
    throw ConfigError(field, field + " must be an array of " + std::to_string(N) + " numbers, got " +
                                 (value.is_array() ? std::to_string(value.size()) + " values" : type_name(value)));
  }
  std::array<double, N> numbers{};
  for (std::size_t i = 0; i < N; ++i) numbers[i] = read_double(value[i], field + "[" + std::to_string(i) + "]");
  return numbers;
}

//! A parameter vector: an array of exactly the kind's parameter count of numbers.
Weights read_parameters(const json& value, const std::string& field, ControllerKind kind) {
  const int expected = parameter_count(kind);
  if (!value.is_array()) {
    throw ConfigError(field, field + " must be an array of " + std::to_string(expected) +
                                 " numbers for controller.kind " + to_string(kind) + ", got " +
                                 type_name(value));
  }
  require_parameter_count(field, kind, static_cast<int>(value.size()));
  Weights numbers;
  for (std::size_t i = 0; i < value.size(); ++i) {
    numbers.push_back(read_double(value[i], field + "[" + std::to_string(i) + "]"));
  }
  return numbers;
}

//! Reads the keys of `object` through `table`; any other key is an error naming it.
void read_object(const json& object, const std::string& path, const FieldTable& table,
                 const std::vector<std::string>& extra_keys = {}) {
  if (!object.is_object()) wrong_type(path.empty() ? "the document" : path, "an object", object);
  // Every field is read, so that one answer names every bad one.
  std::vector<FieldError> errors;
  for (const auto& [key, value] : object.items()) {
    const std::string field = join(path, key);
    if (const auto reader = table.find(key); reader != table.end()) {
      try {
        reader->second(value, field);
      } catch (const ConfigError& e) {
        errors.insert(errors.end(), e.errors().begin(), e.errors().end());
      }
    } else if (std::find(extra_keys.begin(), extra_keys.end(), key) == extra_keys.end()) {
      // The caller's keys are fields here too (weights, torques, realtime_factor, run …).
      std::vector<std::string> names = extra_keys;
      for (const auto& entry : table) names.push_back(entry.first);
      std::sort(names.begin(), names.end());
      std::string known;
      for (const auto& name : names) known += (known.empty() ? "" : ", ") + name;
      errors.push_back({field, "unknown field " + field + " (known here: " + known + ")"});
    }
  }
  if (!errors.empty()) throw ConfigError(std::move(errors));
}

FieldReader number_into(double& target) {
  return [&target](const json& v, const std::string& f) { target = read_double(v, f); };
}
FieldReader int_into(int& target) {
  return [&target](const json& v, const std::string& f) { target = read_int(v, f); };
}
FieldReader bool_into(bool& target) {
  return [&target](const json& v, const std::string& f) {
    if (!v.is_boolean()) wrong_type(f, "true or false", v);
    target = v.get<bool>();
  };
}
FieldReader object_into(FieldTable table) {
  return [table = std::move(table)](const json& v, const std::string& f) { read_object(v, f, table); };
}

//! One of a fixed set of names, those to_string() gives the enum's values.
template <class Enum>
Enum read_choice(const json& value, const std::string& field, std::initializer_list<Enum> choices) {
  std::string rule;  // `"a" or "b"`, or `one of "a", "b", "c"`
  std::size_t i = 0;
  for (Enum choice : choices) {
    rule += (i == 0 ? "" : choices.size() == 2 ? " or " : ", ") + std::string("\"") + to_string(choice) + "\"";
    ++i;
  }
  if (choices.size() > 2) rule = "one of " + rule;
  if (!value.is_string()) wrong_type(field, rule.c_str(), value);
  const auto name = value.get<std::string>();
  for (Enum choice : choices) {
    if (name == to_string(choice)) return choice;
  }
  throw ConfigError(field, field + " must be " + rule + ", got \"" + name + "\"");
}

TrajectoryKind read_trajectory_kind(const json& value, const std::string& field) {
  return read_choice(value, field,
                     {TrajectoryKind::paper, TrajectoryKind::circle, TrajectoryKind::figure_eight,
                      TrajectoryKind::waypoints});
}

//! An array of at most `most` numbers (the count's rule is validate's; this bound keeps a huge
//! array from being read at all).
std::vector<double> read_number_list(const json& value, const std::string& field, std::size_t most) {
  if (!value.is_array()) wrong_type(field, "an array of numbers", value);
  if (value.size() > most) {
    throw ConfigError(field, field + " must have at most " + std::to_string(most) + " values, got " +
                                 std::to_string(value.size()));
  }
  std::vector<double> numbers;
  numbers.reserve(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) {
    const json& v = value[i];
    const bool plain = v.is_number() && std::isfinite(v.get<double>());  // no field name unless needed
    numbers.push_back(plain ? v.get<double>() : read_double(v, field + "[" + std::to_string(i) + "]"));
  }
  return numbers;
}

//! trajectory.points: [[x, y], ...], each pair named by its index when malformed.
std::vector<std::array<double, 2>> read_points(const json& value, const std::string& field) {
  if (!value.is_array()) wrong_type(field, "an array of [x, y] pairs", value);
  if (value.size() > static_cast<std::size_t>(kMaxWaypoints)) {
    throw ConfigError(field, field + " must have at most " + std::to_string(kMaxWaypoints) + " points, got " +
                                 std::to_string(value.size()));
  }
  std::vector<std::array<double, 2>> points;
  points.reserve(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) {
    const json& p = value[i];
    // The field's name is built only for an error: 10 000 points would otherwise cost 30 000
    // strings, several times the spline's own solve.
    if (p.is_array() && p.size() == 2 && p[0].is_number() && p[1].is_number()) {
      const std::array<double, 2> point{p[0].get<double>(), p[1].get<double>()};
      if (std::isfinite(point[0]) && std::isfinite(point[1])) {
        points.push_back(point);
        continue;
      }
    }
    points.push_back(read_numbers<2>(p, field + "[" + std::to_string(i) + "]"));
  }
  return points;
}

ControllerKind read_kind(const json& value, const std::string& field) {
  return read_choice(value, field,
                     {ControllerKind::cdnc, ControllerKind::kanayama, ControllerKind::ramsete, ControllerKind::mpc});
}

void read_config(const json& doc, Config& c, const std::vector<std::string>& extra_keys) {
  // The kind fixes the length of pso.lower/upper and their defaults, wherever it stands in the
  // document: resolve it first.
  if (doc.is_object()) {
    if (auto controller = doc.find("controller"); controller != doc.end() && controller->is_object()) {
      if (auto kind = controller->find("kind"); kind != controller->end()) {
        use_kind(c, read_kind(*kind, "controller.kind"));
      }
    }
  }
  FieldTable robot = {
      {"wheel_radius", number_into(c.robot.wheel_radius)},
      {"track_width", number_into(c.robot.track_width)},
      {"mass", number_into(c.robot.mass)},
      {"inertia", number_into(c.robot.inertia)},
      {"max_wheel_speed", number_into(c.robot.max_wheel_speed)},
  };
  // The kind-specific fields are noted as read, for validate() to refuse those of another kind.
  bool duration_given = false;
  const auto named = [&](const char* name, FieldReader read) {
    return std::pair<const std::string, FieldReader>(name, [&c, name, read](const json& v, const std::string& f) {
      c.trajectory.named.push_back(name);
      read(v, f);
    });
  };
  WaypointPath& path = c.trajectory.waypoints;
  FieldTable trajectory = {
      {"kind", [&](const json& v, const std::string& f) { c.trajectory.kind = read_trajectory_kind(v, f); }},
      {"duration", [&](const json& v, const std::string& f) {
         c.trajectory.duration = read_double(v, f);
         duration_given = true;
       }},
      named("radius", number_into(c.trajectory.radius)),
      named("amplitude", number_into(c.trajectory.amplitude)),
      named("period", number_into(c.trajectory.period)),
      named("points", [&path](const json& v, const std::string& f) { path.points = read_points(v, f); }),
      named("times", [&path](const json& v, const std::string& f) {
        if (v.is_null()) {
          path.times.reset();  // null: left out, as config_to_json writes it
        } else {
          path.times = read_number_list(v, f, kMaxWaypoints + 1);
        }
      }),
      named("speed", number_into(path.speed)),
      named("interpolation", [&path](const json& v, const std::string& f) {
        path.interpolation = read_choice(v, f, {Interpolation::cubic, Interpolation::linear});
      }),
      named("closed", [&path](const json& v, const std::string& f) {
        if (!v.is_boolean()) wrong_type(f, "true or false", v);
        path.closed = v.get<bool>();
      }),
  };
  FieldTable pose = {
      {"x", number_into(c.initial_pose.x)},
      {"y", number_into(c.initial_pose.y)},
      {"theta", number_into(c.initial_pose.theta)},
  };
  FieldTable disturbance = {
      {"amplitude", number_into(c.disturbance.amplitude)},
      {"frequency", number_into(c.disturbance.frequency)},
  };
  FieldTable controller = {
      {"kind", [](const json&, const std::string&) {}},  // read above
      {"torque_limit", number_into(c.controller.torque_limit)},
      {"mpc", object_into({{"discount", number_into(c.controller.mpc.discount)},
                           {"max_iterations", int_into(c.controller.mpc.max_iterations)},
                           {"tolerance", number_into(c.controller.mpc.tolerance)}})},
  };
  FieldTable pso = {
      {"particles", int_into(c.pso.particles)},
      {"iterations", int_into(c.pso.iterations)},
      {"inertia", number_into(c.pso.inertia)},
      {"c1", number_into(c.pso.c1)},
      {"c2", number_into(c.pso.c2)},
      {"velocity_clamp", number_into(c.pso.velocity_clamp)},
      {"lower", [&](const json& v, const std::string& f) {
         c.pso.lower = read_parameters(v, f, c.controller.kind);
       }},
      {"upper", [&](const json& v, const std::string& f) {
         c.pso.upper = read_parameters(v, f, c.controller.kind);
       }},
      {"seed", [&](const json& v, const std::string& f) {
         c.pso.seed = static_cast<std::uint64_t>(read_integer(v, f, 0, 9007199254740992.0));  // 2^53
       }},
  };
  FieldTable tuning = {
      {"mode", [&](const json& v, const std::string& f) {
         c.tuning.mode = read_choice(v, f, {TuningMode::online, TuningMode::offline});
       }},
      {"horizon", int_into(c.tuning.horizon)},
      {"warmup_iterations", int_into(c.tuning.warmup_iterations)},
      {"terminal_weight", number_into(c.tuning.terminal_weight)},
      {"discount", number_into(c.tuning.discount)},
      {"first_weight", number_into(c.tuning.first_weight)},
      {"horizon_cost_weights", [&](const json& v, const std::string& f) {
         c.tuning.horizon_cost_weights = read_numbers<kCostTerms>(v, f);
       }},
      {"rescatter", [&](const json& v, const std::string& f) {
         if (!v.is_boolean()) wrong_type(f, "true or false", v);
         c.tuning.rescatter = v.get<bool>();
       }},
      {"cost_weights", [&](const json& v, const std::string& f) {
         c.tuning.cost_weights = read_numbers<kCostTerms>(v, f);
       }},
      {"optimizer", [&](const json& v, const std::string& f) {
         c.tuning.optimizer = read_choice(
             v, f, {OptimizerKind::pso, OptimizerKind::cmaes, OptimizerKind::xnes, OptimizerKind::sade});
       }},
      {"evaluations", int_into(c.tuning.evaluations)},
      {"cmaes", object_into({{"population", int_into(c.tuning.cmaes.population)},
                             {"sigma0", number_into(c.tuning.cmaes.sigma0)},
                             {"cc", number_into(c.tuning.cmaes.cc)},
                             {"cs", number_into(c.tuning.cmaes.cs)},
                             {"c1", number_into(c.tuning.cmaes.c1)},
                             {"cmu", number_into(c.tuning.cmaes.cmu)},
                             {"force_bounds", bool_into(c.tuning.cmaes.force_bounds)}})},
      {"xnes", object_into({{"population", int_into(c.tuning.xnes.population)},
                            {"sigma0", number_into(c.tuning.xnes.sigma0)},
                            {"eta_mu", number_into(c.tuning.xnes.eta_mu)},
                            {"eta_sigma", number_into(c.tuning.xnes.eta_sigma)},
                            {"eta_b", number_into(c.tuning.xnes.eta_b)},
                            {"force_bounds", bool_into(c.tuning.xnes.force_bounds)}})},
      {"sade", object_into({{"population", int_into(c.tuning.sade.population)},
                            {"variant", int_into(c.tuning.sade.variant)},
                            {"variant_adptv", int_into(c.tuning.sade.variant_adptv)}})},
  };
  PlantParams& plant = c.plant;
  // plant.robot.*: null is the nominal robot's value, as config_to_json writes it.
  const auto optional_number = [](std::optional<double>& target) -> FieldReader {
    return [&target](const json& v, const std::string& f) {
      if (v.is_null()) {
        target.reset();
      } else {
        target = read_double(v, f);
      }
    };
  };
  FieldTable plant_fields = {
      {"engine", [&](const json& v, const std::string& f) {
         plant.engine = read_choice(v, f, {PlantEngine::model, PlantEngine::mujoco});
       }},
      {"robot", object_into({{"mass", optional_number(plant.mass)},
                             {"inertia", optional_number(plant.inertia)},
                             {"wheel_radius", optional_number(plant.wheel_radius)},
                             {"track_width", optional_number(plant.track_width)}})},
      {"substeps", [&](const json& v, const std::string& f) {
         if (v.is_null()) {
           plant.substeps.reset();
         } else {
           plant.substeps = read_int(v, f);
         }
       }},
      {"sensing", object_into({{"latency", number_into(plant.sensing.latency)},
                               {"position_noise", number_into(plant.sensing.position_noise)},
                               {"heading_noise", number_into(plant.sensing.heading_noise)},
                               {"velocity_noise", number_into(plant.sensing.velocity_noise)},
                               {"seed", [&](const json& v, const std::string& f) {
                                  plant.sensing.seed = static_cast<std::uint64_t>(
                                      read_integer(v, f, 0, static_cast<double>(kMaxSeed)));
                                }}})},
      {"actuator", object_into({{"latency", number_into(plant.actuator.latency)},
                                {"time_constant", number_into(plant.actuator.time_constant)}})},
      {"mujoco", object_into({{"timestep", number_into(plant.mujoco.timestep)},
                              {"integrator", [&](const json& v, const std::string& f) {
                                 plant.mujoco.integrator =
                                     read_choice(v, f, {MujocoIntegrator::euler, MujocoIntegrator::rk4});
                               }},
                              {"friction", number_into(plant.mujoco.friction)},
                              {"wheel_mass", number_into(plant.mujoco.wheel_mass)}})},
  };
  const FieldTable top = {
      {"robot", object_into(std::move(robot))},
      {"trajectory", object_into(std::move(trajectory))},
      {"sample_time", number_into(c.sample_time)},
      {"substeps", int_into(c.substeps)},
      {"initial_pose", object_into(std::move(pose))},
      {"disturbance", object_into(std::move(disturbance))},
      {"controller", object_into(std::move(controller))},
      {"pso", object_into(std::move(pso))},
      {"tuning", object_into(std::move(tuning))},
      {"scorecard", object_into({{"settle_time", number_into(c.scorecard.settle_time)}})},
      {"plant", object_into(std::move(plant_fields))},
  };
  // PATHS.md: a waypoint path runs to its last knot unless told otherwise (also when another
  // field could not be read: the rules are checked on what was read).
  const auto default_duration = [&] {
    if (c.trajectory.kind == TrajectoryKind::waypoints && !duration_given) {
      c.trajectory.duration = waypoint_duration(c.trajectory.waypoints);
    }
  };
  try {
    read_object(doc, "", top, extra_keys);
  } catch (const ConfigError&) {
    default_duration();
    throw;
  }
  default_duration();
}

json numbers_to_json(const Weights& values) {
  json array = json::array();
  for (double v : values) array.push_back(number_or_null(v));
  return array;
}

std::vector<Torques> read_torques(const json& value) {
  if (!value.is_array() || value.empty()) {
    throw ConfigError("torques", "torques must be a non-empty array of [tau_right, tau_left] pairs, got " +
                                     (value.is_array() ? std::string("an empty array") : type_name(value)));
  }
  std::vector<Torques> torques;
  torques.reserve(value.size());
  for (std::size_t k = 0; k < value.size(); ++k) {
    const auto pair = read_numbers<2>(value[k], "torques[" + std::to_string(k) + "]");
    torques.push_back({pair[0], pair[1]});
  }
  return torques;
}

}  // namespace

json parse_document(std::string_view text) {
  check_document_text(text);  // UTF-8 and nesting depth, before any message quotes the input
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    // The message quotes the last token read, which may end inside a multibyte character.
    throw ConfigError("", to_valid_utf8(std::string("malformed JSON: ") + e.what()));
  } catch (const json::out_of_range& e) {  // 1e999: JSON has no infinity
    throw ConfigError("", to_valid_utf8(std::string("number out of range: ") + e.what()));
  }
  if (!doc.is_object()) throw ConfigError("", "the document must be a JSON object, got " + type_name(doc));
  return doc;
}

Config config_from_json(const json& doc, const std::vector<std::string>& extra_keys) {
  Config config;
  std::vector<FieldError> errors;
  try {
    read_config(doc, config, extra_keys);
  } catch (const ConfigError& e) {
    errors = e.errors();
  }
  // A field that could not be read kept its default; the rules are checked on the others too.
  for (FieldError& e : validation_errors(config)) {
    // A value that could not be read inside an array (trajectory.points[3][1]) is that array's error.
    const bool known = std::any_of(errors.begin(), errors.end(), [&](const FieldError& r) {
      return r.field == e.field || r.field.starts_with(e.field + "[");
    });
    if (!known) errors.push_back(std::move(e));
  }
  if (!errors.empty()) throw ConfigError(std::move(errors));
  return config;
}

json trajectory_to_json(const TrajectoryParams& t) {
  if (t.kind != TrajectoryKind::waypoints) {
    return {{"kind", to_string(t.kind)},
            {"duration", t.duration},
            {"radius", t.radius},
            {"amplitude", t.amplitude},
            {"period", t.period}};
  }
  // Only the kind's own fields, so that the document reads back (radius & co. are refused here).
  const WaypointPath& path = t.waypoints;
  json points = json::array();
  for (const auto& p : path.points) points.push_back({p[0], p[1]});
  return {{"kind", to_string(t.kind)},
          {"duration", t.duration},
          {"points", std::move(points)},
          {"times", path.times ? json(*path.times) : json(nullptr)},
          {"speed", path.speed},
          {"interpolation", to_string(path.interpolation)},
          {"closed", path.closed}};
}

TrajectoryKind trajectory_kind_from_string(const std::string& name, const std::string& field) {
  return read_trajectory_kind(json(name), field);
}

SimulateRequest simulate_request_from_json(const json& doc, const std::vector<std::string>& extra_keys) {
  std::vector<std::string> keys = extra_keys;
  keys.insert(keys.end(), {"weights", "torques"});
  SimulateRequest request;
  request.config = config_from_json(doc, keys);
  const bool has_weights = doc.contains("weights");
  const bool has_torques = doc.contains("torques");
  if (has_weights && has_torques) {
    throw ConfigError("torques", "give either weights or torques, not both");
  }
  const ControllerKind kind = request.config.controller.kind;
  if (!has_weights && !has_torques) {
    // The baselines have textbook gains, mpc its measured weights; the CDNC has no defaults.
    if (const auto& defaults = controller_info(kind).defaults) {
      request.weights = *defaults;
      return request;
    }
    throw ConfigError("weights", "give either weights (" + std::to_string(parameter_count(kind)) +
                                     " numbers) or torques ([[tau_right, tau_left], ...])");
  }
  if (has_weights) request.weights = read_parameters(doc["weights"], "weights", kind);
  if (has_torques) request.torques = read_torques(doc["torques"]);  // the count: simulate_open_loop
  return request;
}

json weights_to_json(const Weights& weights) { return numbers_to_json(weights); }

std::vector<Config> compare_configs_from_json(const json& doc, const std::vector<std::string>& extra_keys) {
  // These fields belong to one kind; compare runs each kind with its own box.
  if (doc.contains("weights")) {
    throw ConfigError("weights", "weights cannot be given to compare: each controller kind is tuned with its own");
  }
  for (const auto& [object, key] : {std::pair{"pso", "lower"}, {"pso", "upper"}, {"controller", "kind"}}) {
    if (auto it = doc.find(object); it != doc.end() && it->is_object() && it->contains(key)) {
      const std::string field = std::string(object) + "." + key;
      throw ConfigError(field, field + " cannot be given to compare: it runs every controller kind, each "
                                       "with its own default box");
    }
  }
  const Config base = config_from_json(doc, extra_keys);
  std::vector<Config> configs;
  for (ControllerKind kind : kControllerKinds) {
    Config config = base;
    use_kind(config, kind);
    validate_for_comparison(config);  // an online comparison runs mpc untuned
    configs.push_back(config);
  }
  return configs;
}

ControllerKind kind_from_string(const std::string& name, const std::string& field) {
  return read_kind(json(name), field);
}

}  // namespace cdnc::io
