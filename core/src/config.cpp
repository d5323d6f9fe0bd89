#include "cdnc/config.hpp"

#include <algorithm>
#include <cmath>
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

double tuning_work(const Config& config) {
  const double samples = config.trajectory.duration / config.sample_time;
  const double evaluations = static_cast<double>(config.pso.particles) * (config.pso.iterations + 1.0);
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
  check.between("scorecard.settle_time", c.scorecard.settle_time, 0.0, kMaxQuantity);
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

const char* to_string(TuningMode mode) {
  return mode == TuningMode::online ? "online" : "offline";
}

}  // namespace cdnc
