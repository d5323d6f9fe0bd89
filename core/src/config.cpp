#include "cdnc/config.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "format_number.hpp"

namespace cdnc {
namespace {

using detail::format;

std::string indexed(const std::string& field, int index) {
  return field + "[" + std::to_string(index) + "]";
}

// The bounds validation sets on each field. They keep a run finite and its numbers meaningful
// (a robot of 10⁷ kg is a typo, not a robot); none is a limit of the model itself. The caps on
// a whole run's work (kMaxSamples, kMaxSimulationSubsteps, kMaxTuningSubsteps) are public, in
// config.hpp.
constexpr double kMaxQuantity = 1e6;      ///< any positive quantity without a bound of its own
constexpr double kMaxExtent = 1e4;        ///< path radius and amplitude [m], wheel speed [rad/s], disturbance frequency [rad/s]
constexpr double kMaxInitialHeading = 1e3;  ///< |initial_pose.theta| [rad]
constexpr double kMaxWheelRadius = 10.0;  ///< [m]
constexpr double kMaxTrackWidth = 100.0;  ///< [m]
constexpr double kMaxSampleTime = 60.0;   ///< [s]
constexpr double kMaxDisturbanceAmplitude = 100.0;
constexpr int kMaxSubsteps = 1000;        ///< RK4 substeps a sample
constexpr int kMaxParticles = 1000;
constexpr int kMaxIterations = 10000;     ///< PSO iterations
constexpr int kMaxWarmupIterations = 100000;
constexpr int kMaxHorizon = 1000;         ///< samples predicted online, and MPC's horizon
constexpr int kMaxSolverIterations = 1000;  ///< MPC's iterations a sample
constexpr double kMaxPsoInertia = 2.0;
constexpr double kMaxPsoAcceleration = 10.0;  ///< c1 and c2
constexpr double kMaxVelocityClamp = 10.0;    ///< a fraction of the box's width
constexpr double kParameterBox = 1e3;         ///< |pso.lower|, |pso.upper| of the kinds without a box of their own
// PLANT.md's ranges for the real plant.
constexpr int kMaxPlantSubsteps = 10000;      ///< plant.substeps
constexpr double kMaxPlantDelay = 10.0;       ///< sensing and actuator latency, the lag's T [s]
constexpr double kMaxNoise = 1.0;             ///< each sensing σ [m, rad, m/s and rad/s]
constexpr double kMinMujocoTimestep = 1e-4;   ///< [s]
constexpr double kMinFriction = 0.01, kMaxFriction = 5.0;
constexpr double kMinWheelMass = 0.001, kMaxWheelMass = 10.0;  ///< [kg]
constexpr double kGridTolerance = 1e-9;       ///< "a multiple of the plant's step", relatively
constexpr int kMaxEvaluations = 10000000;     ///< tuning.evaluations
constexpr int kMaxPopulation = 1000;          ///< tuning.<optimiser>.population

//! Collects every rule a configuration breaks, so that one answer names them all. A field is
//! reported once: its first broken rule.
class Checks {
 public:
  void fail(const std::string& field, std::string message) {
    for (const FieldError& e : errors_) {
      if (e.field == field) return;
    }
    errors_.push_back({field, std::move(message)});
  }

  bool finite(const std::string& field, double value) {
    if (std::isfinite(value)) return true;
    fail(field, field + " must be a finite number, got " + format(value));
    return false;
  }

  //! 0 < value ≤ hi; true when it is.
  bool positive_at_most(const std::string& field, double value, double hi) {
    if (!finite(field, value)) return false;
    if (value > 0 && value <= hi) return true;
    fail(field, field + " must be greater than 0 and at most " + format(hi) + ", got " + format(value));
    return false;
  }

  //! lo ≤ value ≤ hi; true when it is. `subject` is how the message names the field.
  bool between(const std::string& field, double value, double lo, double hi,
               const std::string& subject = {}) {
    const std::string& who = subject.empty() ? field : subject;
    if (!std::isfinite(value)) {
      fail(field, who + " must be a finite number, got " + format(value));
      return false;
    }
    if (value >= lo && value <= hi) return true;
    fail(field, who + " must be between " + format(lo) + " and " + format(hi) + ", got " + format(value));
    return false;
  }

  void int_between(const std::string& field, int value, int lo, int hi) {
    if (value < lo || value > hi) {
      fail(field, field + " must be between " + std::to_string(lo) + " and " + std::to_string(hi) +
                      ", got " + std::to_string(value));
    }
  }

  std::vector<FieldError> take() { return std::move(errors_); }

 private:
  std::vector<FieldError> errors_;
};

//! A pagmo rate: in [0, 1], or exactly −1 (pagmo derives it).
void check_rate(Checks& check, const std::string& field, double value, bool zero_allowed) {
  if (value == -1) return;
  if (std::isfinite(value) && (zero_allowed ? value >= 0 : value > 0) && value <= 1) return;
  check.fail(field, field + " must be " + (zero_allowed ? "between 0 and 1" : "greater than 0 and at most 1") +
                        ", or -1 (pagmo's automatic value), got " + format(value));
}

//! The optimiser's settings and the budget (tuning.optimizer, tuning.evaluations, tuning.<name>).
void check_optimizer(Checks& check, const Config& c) {
  const TuningParams& t = c.tuning;
  check.int_between("tuning.cmaes.population", t.cmaes.population, 5, kMaxPopulation);
  check.positive_at_most("tuning.cmaes.sigma0", t.cmaes.sigma0, 1.0);
  check_rate(check, "tuning.cmaes.cc", t.cmaes.cc, true);
  check_rate(check, "tuning.cmaes.cs", t.cmaes.cs, true);
  check_rate(check, "tuning.cmaes.c1", t.cmaes.c1, true);
  check_rate(check, "tuning.cmaes.cmu", t.cmaes.cmu, true);
  check.int_between("tuning.xnes.population", t.xnes.population, 4, kMaxPopulation);
  check_rate(check, "tuning.xnes.sigma0", t.xnes.sigma0, false);
  check_rate(check, "tuning.xnes.eta_mu", t.xnes.eta_mu, false);
  check_rate(check, "tuning.xnes.eta_sigma", t.xnes.eta_sigma, false);
  check_rate(check, "tuning.xnes.eta_b", t.xnes.eta_b, false);
  check.int_between("tuning.sade.population", t.sade.population, 7, kMaxPopulation);
  check.int_between("tuning.sade.variant", t.sade.variant, 1, 18);
  check.int_between("tuning.sade.variant_adptv", t.sade.variant_adptv, 1, 2);
  if (t.evaluations != 0) {
    // At least one generation (one PSO iteration) of the configured optimiser's population.
    const int population = population_size(c);
    if (t.evaluations < population || t.evaluations > kMaxEvaluations) {
      check.fail("tuning.evaluations",
                 "tuning.evaluations must be 0 (pso.particles × pso.iterations) or between the population size " +
                     std::to_string(population) + " of tuning.optimizer " + to_string(t.optimizer) + " and " +
                     std::to_string(kMaxEvaluations) + ", got " + std::to_string(t.evaluations));
    }
  }
}

void check_mpc(Checks& check, const MpcSettings& m) {
  if (!(m.discount > 0 && m.discount <= 1)) {
    check.fail("controller.mpc.discount",
               "controller.mpc.discount must be greater than 0 and at most 1, got " + format(m.discount));
  }
  check.int_between("controller.mpc.max_iterations", m.max_iterations, 1, kMaxSolverIterations);
  if (!(m.tolerance >= 0 && m.tolerance < 1)) {
    check.fail("controller.mpc.tolerance",
               "controller.mpc.tolerance must be at least 0 and below 1, got " + format(m.tolerance));
  }
}

//! n with |n·step − value| ≤ 1e-9·max(value, step), if `value` is a whole number of steps.
std::optional<long long> steps_in(double value, double step) {
  const double n = std::round(value / step);
  if (std::abs(n * step - value) <= kGridTolerance * std::max(value, step)) return static_cast<long long>(n);
  return std::nullopt;
}

void check_plant(Checks& check, const Config& c, double samples, bool grid_ok) {
  const PlantParams& p = c.plant;
  const auto robot_value = [&](const char* name, const std::optional<double>& value, double hi) {
    if (value) check.positive_at_most(std::string("plant.robot.") + name, *value, hi);
  };
  robot_value("wheel_radius", p.wheel_radius, kMaxWheelRadius);
  robot_value("track_width", p.track_width, kMaxTrackWidth);
  robot_value("mass", p.mass, kMaxQuantity);
  robot_value("inertia", p.inertia, kMaxQuantity);
  if (p.substeps) check.int_between("plant.substeps", *p.substeps, 1, kMaxPlantSubsteps);

  const SensingParams& s = p.sensing;
  const bool sensing_latency_ok = check.between("plant.sensing.latency", s.latency, 0.0, kMaxPlantDelay);
  check.between("plant.sensing.position_noise", s.position_noise, 0.0, kMaxNoise);
  check.between("plant.sensing.heading_noise", s.heading_noise, 0.0, kMaxNoise);
  check.between("plant.sensing.velocity_noise", s.velocity_noise, 0.0, kMaxNoise);
  if (s.seed > kMaxSeed) {
    check.fail("plant.sensing.seed", "plant.sensing.seed must be between 0 and 9007199254740992 (2^53), got " +
                                         std::to_string(s.seed));
  }
  const ActuatorParams& a = p.actuator;
  const bool actuator_latency_ok = check.between("plant.actuator.latency", a.latency, 0.0, kMaxPlantDelay);
  check.between("plant.actuator.time_constant", a.time_constant, 0.0, kMaxPlantDelay);

  const MujocoParams& m = p.mujoco;
  check.between("plant.mujoco.friction", m.friction, kMinFriction, kMaxFriction);
  check.between("plant.mujoco.wheel_mass", m.wheel_mass, kMinWheelMass, kMaxWheelMass);
  bool timestep_ok = true;
  if (!std::isfinite(m.timestep) || m.timestep < kMinMujocoTimestep) {
    check.fail("plant.mujoco.timestep", "plant.mujoco.timestep must be at least " + format(kMinMujocoTimestep) +
                                            " s, got " + format(m.timestep));
    timestep_ok = false;
  } else if (grid_ok && (!steps_in(c.sample_time, m.timestep) || *steps_in(c.sample_time, m.timestep) < 1)) {
    check.fail("plant.mujoco.timestep", "plant.mujoco.timestep must divide sample_time " + format(c.sample_time) +
                                            " s into a whole number of steps, got " + format(m.timestep));
    timestep_ok = false;
  }
  if (p.engine == PlantEngine::mujoco) {
    const RobotParams real = real_robot(c);
    // The chassis carries what the wheels do not: both must be left something.
    if (2 * m.wheel_mass >= real.mass) {
      check.fail("plant.mujoco.wheel_mass", "plant.mujoco.wheel_mass × 2 must be less than the real robot's mass " +
                                                format(real.mass) + " kg, got " + format(m.wheel_mass));
    } else if (mujoco_wheels_yaw_inertia(real, m.wheel_mass) >= real.inertia) {
      check.fail("plant.mujoco.wheel_mass",
                 "the two wheels' yaw inertia (" + format(mujoco_wheels_yaw_inertia(real, m.wheel_mass)) +
                     " kg·m² with plant.mujoco.wheel_mass " + format(m.wheel_mass) +
                     ") must be less than the real robot's inertia " + format(real.inertia) + " kg·m²");
    }
  }

  // The plant's own step, and the latencies on its grid.
  if (!grid_ok || (p.substeps && (*p.substeps < 1 || *p.substeps > kMaxPlantSubsteps))) return;
  const bool mujoco = p.engine == PlantEngine::mujoco;
  if (mujoco && !timestep_ok) return;
  const double steps_per_sample =
      mujoco ? static_cast<double>(*steps_in(c.sample_time, m.timestep)) : p.substeps.value_or(c.substeps);
  const double step = mujoco ? m.timestep : c.sample_time / steps_per_sample;
  const std::string step_name = mujoco ? "plant.mujoco.timestep" : "the plant's step sample_time / plant.substeps";
  const auto on_grid = [&](const char* field, double latency, bool ok) {
    if (ok && latency > 0 && !steps_in(latency, step)) {
      check.fail(field, std::string(field) + " must be a multiple of " + step_name + " (" + format(step) +
                            " s), got " + format(latency));
    }
  };
  on_grid("plant.sensing.latency", s.latency, sensing_latency_ok);
  on_grid("plant.actuator.latency", a.latency, actuator_latency_ok);
  if (samples * steps_per_sample > kMaxSimulationSubsteps) {
    check.fail(mujoco ? "plant.mujoco.timestep" : "plant.substeps",
               "samples × the plant's steps a sample must be at most " + format(kMaxSimulationSubsteps) +
                   ", got " + format(samples * steps_per_sample));
  }
}

}  // namespace

int sample_count(const Config& config) {
  return static_cast<int>(std::lround(config.trajectory.duration / config.sample_time));
}

namespace {

//! Floating-point operations counted as one RK4 substep of the plant (four evaluations of its
//! dynamics, each a few dozen operations and a sine and a cosine) when the MPC's dense linear
//! algebra is added to the work model.
constexpr double kFlopsPerSubstep = 200.0;

//! The MPC's work at one sample, in RK4 substeps: each of (max_iterations + 1) iterations
//! predicts the horizon once, and forms the dense Gauss-Newton system JᵀJ (rows × n², with
//! n = 2H inputs and rows = 5H + 2 residuals) and factors it (n³ / 3): O(H³) an iteration.
double mpc_work_per_sample(const Config& config) {
  const double h = config.tuning.horizon;
  const double n = 2.0 * h, rows = 5.0 * h + 2.0;
  const double cubic = (rows * n * n + n * n * n / 3.0) / kFlopsPerSubstep;
  return (config.controller.mpc.max_iterations + 1.0) * (h * config.substeps + cubic);
}

}  // namespace

double mpc_work(const Config& config) {
  if (config.controller.kind != ControllerKind::mpc) return 0;
  return config.trajectory.duration / config.sample_time * mpc_work_per_sample(config);
}

long long tuning_budget(const Config& config) {
  return config.tuning.evaluations > 0
             ? config.tuning.evaluations
             : static_cast<long long>(config.pso.particles) * config.pso.iterations;
}

int population_size(const Config& config) {
  switch (config.tuning.optimizer) {
    case OptimizerKind::pso: return config.pso.particles;
    case OptimizerKind::cmaes: return config.tuning.cmaes.population;
    case OptimizerKind::xnes: return config.tuning.xnes.population;
    case OptimizerKind::sade: return config.tuning.sade.population;
  }
  return config.pso.particles;
}

double tuning_work(const Config& config) {
  const double samples = config.trajectory.duration / config.sample_time;
  // Pso's own count (particles × (iterations + 1)) when no budget is set: the cap as it was.
  const double evaluations = static_cast<double>(population_size(config)) + static_cast<double>(tuning_budget(config));
  if (config.tuning.mode == TuningMode::online) {
    const double warmup = static_cast<double>(config.pso.particles) *
                          std::max(0, config.tuning.warmup_iterations - config.pso.iterations);
    return (samples * evaluations + warmup) * config.tuning.horizon * config.substeps;
  }
  if (config.controller.kind == ControllerKind::mpc) {
    // An MPC episode solves at every sample: each solver iteration predicts the horizon once
    // (the worst case: max_iterations of them, and the solution's own pass). The O(H³) step of
    // each iteration is bounded per episode by validate() (mpc_work, kMaxMpcWork), not here:
    // counted here at its worst case it would refuse the default MPC tuning job.
    const double per_sample = (config.controller.mpc.max_iterations + 1.0) * config.tuning.horizon;
    return (evaluations + 1.0) * samples * per_sample * config.substeps;
  }
  return (evaluations + 1.0) * samples * config.substeps;
}

std::vector<FieldError> validation_errors(const Config& c) {
  Checks check;
  const RobotParams& r = c.robot;
  check.positive_at_most("robot.wheel_radius", r.wheel_radius, kMaxWheelRadius);
  check.positive_at_most("robot.track_width", r.track_width, kMaxTrackWidth);
  check.positive_at_most("robot.mass", r.mass, kMaxQuantity);
  check.positive_at_most("robot.inertia", r.inertia, kMaxQuantity);
  check.positive_at_most("robot.max_wheel_speed", r.max_wheel_speed, kMaxExtent);

  const TrajectoryParams& p = c.trajectory;
  const bool waypoints = p.kind == TrajectoryKind::waypoints;
  for (const std::string& name : p.named) {
    if (is_waypoint_field(name) == waypoints) continue;
    const std::string field = "trajectory." + name;
    check.fail(field, field + " is not a field of trajectory.kind \"" + to_string(p.kind) + "\" (" +
                          (waypoints ? "radius, amplitude and period belong to circle and figure_eight"
                                     : "points, times, speed, interpolation and closed belong to waypoints") +
                          ")");
  }
  bool path_ok = true;
  if (waypoints) {
    try {
      validate_waypoints(p.waypoints);  // the path's first broken rule, naming the point or time
    } catch (const ConfigError& e) {
      check.fail(e.field(), e.what());
      path_ok = false;
    }
  }
  check.positive_at_most("trajectory.radius", p.radius, kMaxExtent);
  check.positive_at_most("trajectory.amplitude", p.amplitude, kMaxExtent);
  check.positive_at_most("trajectory.period", p.period, kMaxQuantity);
  // An invalid path's default duration (its last knot) is no number of the user's: not reported.
  const bool duration_ok = (!path_ok && !(p.duration > 0)) ? false
                                                           : check.positive_at_most("trajectory.duration", p.duration, kMaxQuantity);

  const bool sample_time_ok = check.positive_at_most("sample_time", c.sample_time, kMaxSampleTime);
  check.int_between("substeps", c.substeps, 1, kMaxSubsteps);
  const double samples = std::round(p.duration / c.sample_time);
  if (!duration_ok || !sample_time_ok) {
    // The sample count follows from two numbers already reported.
  } else if (!(samples >= 1 && samples <= kMaxSamples)) {
    check.fail("trajectory.duration", "trajectory.duration / sample_time must give between 1 and " +
                                          std::to_string(kMaxSamples) + " samples, got " + format(samples));
  } else if (samples * c.substeps > kMaxSimulationSubsteps) {
    check.fail("substeps", "samples × substeps must be at most " + format(kMaxSimulationSubsteps) +
                               ", got " + format(samples * c.substeps));
  }

  check.between("initial_pose.x", c.initial_pose.x, -kMaxQuantity, kMaxQuantity);
  check.between("initial_pose.y", c.initial_pose.y, -kMaxQuantity, kMaxQuantity);
  check.between("initial_pose.theta", c.initial_pose.theta, -kMaxInitialHeading, kMaxInitialHeading);
  check.between("disturbance.amplitude", c.disturbance.amplitude, -kMaxDisturbanceAmplitude, kMaxDisturbanceAmplitude);
  check.between("disturbance.frequency", c.disturbance.frequency, -kMaxExtent, kMaxExtent);
  check.positive_at_most("controller.torque_limit", c.controller.torque_limit, kMaxQuantity);
  check_mpc(check, c.controller.mpc);
  if (c.controller.kind == ControllerKind::mpc && duration_ok && sample_time_ok && c.tuning.horizon >= 1 &&
      c.tuning.horizon <= kMaxHorizon && c.controller.mpc.max_iterations >= 1 && mpc_work(c) > kMaxMpcWork) {
    check.fail("tuning.horizon",
               "the MPC would do the work of " + format(mpc_work(c)) + " RK4 substeps (samples × "
               "(controller.mpc.max_iterations + 1) × (horizon × substeps + its O(horizon³) solve)); the cap "
               "is " + format(kMaxMpcWork) + ": lower tuning.horizon, controller.mpc.max_iterations or "
               "trajectory.duration");
  }

  const PsoParams& s = c.pso;
  check.int_between("pso.particles", s.particles, 1, kMaxParticles);
  check.int_between("pso.iterations", s.iterations, 1, kMaxIterations);
  check.between("pso.inertia", s.inertia, 0.0, kMaxPsoInertia);
  check.between("pso.c1", s.c1, 0.0, kMaxPsoAcceleration);
  check.between("pso.c2", s.c2, 0.0, kMaxPsoAcceleration);
  check.positive_at_most("pso.velocity_clamp", s.velocity_clamp, kMaxVelocityClamp);
  const ControllerInfo& info = controller_info(c.controller.kind);
  const int count = parameter_count(c.controller.kind);
  for (const auto* bound : {"pso.lower", "pso.upper"}) {
    const int size = std::string(bound) == "pso.lower" ? s.lower.size() : s.upper.size();
    if (size != count) {
      check.fail(bound, std::string(bound) + " must have " + std::to_string(count) +
                            " values for controller.kind " + to_string(c.controller.kind) +
                            ", got " + std::to_string(size));
    }
  }
  const int common = std::min({count, static_cast<int>(s.lower.size()), static_cast<int>(s.upper.size())});
  for (int i = 0; i < common; ++i) {
    // The form shows the box as one row per parameter: its name is what the user looks for.
    const std::string name(info.parameters[i]);
    const std::string lower = indexed("pso.lower", i), upper = indexed("pso.upper", i);
    // MPC's weights have a box of their own (BASELINES.md): PSO must not search outside it.
    const bool own_box = c.controller.kind == ControllerKind::mpc;
    const double lo = own_box ? info.lower[i] : -kParameterBox, hi = own_box ? info.upper[i] : kParameterBox;
    const bool lower_ok = check.between(lower, s.lower[i], lo, hi, name + "'s lower bound (" + lower + ")");
    const bool upper_ok = check.between(upper, s.upper[i], lo, hi, name + "'s upper bound (" + upper + ")");
    if (lower_ok && upper_ok && s.lower[i] > s.upper[i]) {
      check.fail(upper, name + "'s upper bound (" + upper + ") must be at least its lower bound " +
                            format(s.lower[i]) + ", got " + format(s.upper[i]));
    }
  }

  const TuningParams& t = c.tuning;
  check.int_between("tuning.horizon", t.horizon, 1, kMaxHorizon);
  check.int_between("tuning.warmup_iterations", t.warmup_iterations, 1, kMaxWarmupIterations);
  check.between("tuning.terminal_weight", t.terminal_weight, 0.0, kMaxQuantity);
  check.positive_at_most("tuning.discount", t.discount, 1.0);
  check.positive_at_most("tuning.first_weight", t.first_weight, kMaxQuantity);
  for (int i = 0; i < kCostTerms; ++i) {
    check.between(indexed("tuning.horizon_cost_weights", i), t.horizon_cost_weights[i], 0.0, kMaxQuantity);
  }
  for (int i = 0; i < kCostTerms; ++i) {
    check.between(indexed("tuning.cost_weights", i), t.cost_weights[i], 0.0, kMaxQuantity);
  }
  check_optimizer(check, c);
  check.between("scorecard.settle_time", c.scorecard.settle_time, 0.0, kMaxQuantity);
  check_plant(check, c, samples, duration_ok && sample_time_ok && samples >= 1 && samples <= kMaxSamples);
  return check.take();
}

void validate(const Config& config) {
  auto errors = validation_errors(config);
  if (!errors.empty()) throw ConfigError(std::move(errors));
}

bool is_waypoint_field(const std::string& name) {
  return name == "points" || name == "times" || name == "speed" || name == "interpolation" || name == "closed";
}

void validate(const MpcSettings& settings) {
  Checks check;
  check_mpc(check, settings);
  auto errors = check.take();
  if (!errors.empty()) throw ConfigError(std::move(errors));
}

void require_parameter_count(const std::string& field, ControllerKind kind, int count) {
  const int expected = parameter_count(kind);
  if (count != expected) {
    throw ConfigError(field, field + " must have " + std::to_string(expected) +
                                 " values for controller.kind " + to_string(kind) + ", got " +
                                 std::to_string(count));
  }
}

void use_kind(Config& config, ControllerKind kind) {
  config.controller.kind = kind;
  config.pso.lower = controller_info(kind).lower;
  config.pso.upper = controller_info(kind).upper;
}

void use_trajectory_kind(Config& config, TrajectoryKind kind) {
  config.trajectory.kind = kind;
  if (kind != TrajectoryKind::waypoints) return;
  config.trajectory.waypoints = example_waypoint_path();
  config.trajectory.duration = waypoint_duration(config.trajectory.waypoints);
}

Config default_config(ControllerKind kind) {
  Config config;
  use_kind(config, kind);
  // MPC is tuned offline only (validate_for_tuning): its default configuration can be tuned.
  if (kind == ControllerKind::mpc) config.tuning.mode = TuningMode::offline;
  return config;
}

namespace {

void require_tuning_work(const Config& config) {
  const double work = tuning_work(config);
  if (work > kMaxTuningSubsteps) {
    throw ConfigError("pso.iterations",
                      "the tuning job would integrate " + format(work) +
                          " RK4 substeps (samples × particles × (iterations + 1) × horizon × "
                          "substeps online, × episodes offline); the cap is " +
                          format(kMaxTuningSubsteps) + ": lower pso.iterations, pso.particles, "
                          "tuning.horizon, substeps or trajectory.duration");
  }
}

}  // namespace

void validate_for_comparison(const Config& config) {
  validate(config);
  // An online comparison runs MPC untuned: there is no tuning work to cap.
  if (config.controller.kind == ControllerKind::mpc && config.tuning.mode == TuningMode::online) return;
  require_tuning_work(config);
}

void validate_for_tuning(const Config& config) {
  validate(config);
  if (config.controller.kind == ControllerKind::mpc && config.tuning.mode == TuningMode::online) {
    throw ConfigError("tuning.mode",
                      "tuning.mode must be offline for controller.kind mpc, got online: MPC already "
                      "optimises at every sample (tune its weights offline, or simulate it)");
  }
  require_tuning_work(config);
}

const char* to_string(TrajectoryKind kind) {
  switch (kind) {
    case TrajectoryKind::paper: return "paper";
    case TrajectoryKind::circle: return "circle";
    case TrajectoryKind::figure_eight: return "figure_eight";
    case TrajectoryKind::waypoints: return "waypoints";
  }
  return "?";
}

RobotParams real_robot(const Config& config) {
  RobotParams real = config.robot;
  const PlantParams& p = config.plant;
  if (p.wheel_radius) real.wheel_radius = *p.wheel_radius;
  if (p.track_width) real.track_width = *p.track_width;
  if (p.mass) real.mass = *p.mass;
  if (p.inertia) real.inertia = *p.inertia;
  return real;
}

Config with_model_plant(Config config) {
  config.plant = PlantParams{};
  return config;
}

int plant_substeps(const Config& config) { return config.plant.substeps.value_or(config.substeps); }

double mujoco_wheels_yaw_inertia(const RobotParams& robot, double wheel_mass) {
  // Each wheel a thin disc (m·r²/4 about a diameter, the yaw axis's direction) at L/2 from the
  // yaw axis: the inertia core/models/differential_drive.xml gives it.
  const double half_track = robot.track_width / 2;
  return 2 * wheel_mass * (robot.wheel_radius * robot.wheel_radius / 4 + half_track * half_track);
}

const char* to_string(PlantEngine engine) { return engine == PlantEngine::model ? "model" : "mujoco"; }

const char* to_string(MujocoIntegrator integrator) {
  return integrator == MujocoIntegrator::euler ? "euler" : "rk4";
}

const char* to_string(OptimizerKind kind) {
  switch (kind) {
    case OptimizerKind::pso: return "pso";
    case OptimizerKind::cmaes: return "cmaes";
    case OptimizerKind::xnes: return "xnes";
    case OptimizerKind::sade: return "sade";
  }
  return "?";
}

const char* to_string(TuningMode mode) {
  return mode == TuningMode::online ? "online" : "offline";
}

}  // namespace cdnc
