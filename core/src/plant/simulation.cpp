#include "cdnc/plant/simulation.hpp"

#include <limits>
#include <stdexcept>
#include <string>

#include "cdnc/controllers/mpc.hpp"
#include "plant/plant_loop.hpp"
#include "plant/real_plant.hpp"

namespace cdnc {

const char* to_string(Outcome outcome) {
  switch (outcome) {
    case Outcome::completed: return "completed";
    case Outcome::cancelled: return "cancelled";
    case Outcome::diverged: return "diverged";
  }
  return "?";
}

RunGrid make_run_grid(const Config& config, int extra_reference_samples) {
  RunGrid grid;
  grid.samples = sample_count(config);
  grid.reference = make_reference(config.trajectory, config.robot, config.sample_time,
                                  grid.samples + extra_reference_samples);
  grid.disturbance =
      disturbance_table(config.disturbance, config.sample_time, config.substeps, grid.samples);
  grid.warnings = feasibility_warnings(grid.reference, config.robot, config.sample_time, grid.samples);
  detail::append_plant_warnings(config, grid.warnings);
  return grid;
}

PlantColumns plant_columns(const Config& config) {
  const SensingParams& s = config.plant.sensing;
  const ActuatorParams& a = config.plant.actuator;
  return {s.latency > 0 || s.position_noise > 0 || s.heading_noise > 0 || s.velocity_noise > 0,
          a.latency > 0 || a.time_constant > 0};
}

std::vector<SampleColumn> sample_columns(PlantColumns extra) {
  std::vector<SampleColumn> columns(kSampleColumns.begin(), kSampleColumns.end());
  if (extra.measured) columns.insert(columns.end(), kMeasuredColumns.begin(), kMeasuredColumns.end());
  if (extra.applied) columns.insert(columns.end(), kAppliedColumns.begin(), kAppliedColumns.end());
  return columns;
}

SimulationResult simulate(const Config& config, const RunGrid& grid, const Weights& weights) {
  return simulate(config, grid, weights, real_robot(config));
}

namespace {

//! The closed loop of simulate(), asking `stop` (when set) once a sample.
SimulationResult simulate_until(const Config& config, const RunGrid& grid, const Weights& weights,
                                const RobotParams& plant, const std::function<bool()>& stop) {
  if (config.controller.kind == ControllerKind::mpc) {
    // No per-sample law: MPC solves at every sample (its reference runs H samples past N, so
    // it builds its own grid; the disturbance is the same table).
    MpcRunHooks hooks;
    hooks.stop = stop;
    MpcRunResult mpc = simulate_mpc(config, mpc_params(weights, config.controller.mpc), plant, hooks);
    mpc.run.plans = std::move(mpc.plans);
    return std::move(mpc.run);
  }
  ControllerMemory memory;
  return detail::run_real_plant(
      config, plant, grid, grid.samples,
      [&](int k, const RobotState& state, const TrackingError& error) -> std::optional<Torques> {
        if (stop && stop()) return std::nullopt;
        return requested_torques(config, weights, control_input(grid.reference, k, state, error), memory);
      },
      [](const Sample&) {});
}

//! The open loop of simulate_open_loop(), asking `stop` (when set) once a sample.
SimulationResult open_loop_until(const Config& config, const std::vector<Torques>& torques,
                                 const std::function<bool()>& stop) {
  validate(config);
  const RunGrid grid = make_run_grid(config);
  if (static_cast<int>(torques.size()) > grid.samples) {
    throw ConfigError("torques", "torques must have at most " + std::to_string(grid.samples) +
                                     " pairs (one a sample), got " + std::to_string(torques.size()));
  }
  return detail::run_real_plant(
      config, real_robot(config), grid, static_cast<int>(torques.size()),
      [&](int k, const RobotState&, const TrackingError&) -> std::optional<Torques> {
        if (stop && stop()) return std::nullopt;
        return torques[k];  // run_real_plant applies the actuator limit
      },
      [](const Sample&) {});
}

}  // namespace

SimulationResult simulate(const Config& config, const RunGrid& grid, const Weights& weights,
                          const RobotParams& plant) {
  return simulate_until(config, grid, weights, plant, {});
}

SimulationResult simulate(const Config& config, const Weights& weights) {
  validate(config);
  require_parameter_count("weights", config.controller.kind, weights.size());
  return simulate(config, make_run_grid(config), weights);
}

SimulationResult simulate(const SimulationRequest& request) {
  if (!request.weights) return open_loop_until(request.config, *request.torques, request.stop);
  validate(request.config);
  require_parameter_count("weights", request.config.controller.kind, request.weights->size());
  return simulate_until(request.config, make_run_grid(request.config), *request.weights,
                        real_robot(request.config), request.stop);
}

SimulationResult simulate_open_loop(const Config& config, const std::vector<Torques>& torques) {
  return open_loop_until(config, torques, {});
}

double episode_cost(const Config& config, const RunGrid& grid, const Weights& weights,
                    double bound, std::uint64_t* advances) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (config.controller.kind == ControllerKind::mpc) {
    throw std::logic_error("episode_cost cannot run controller.kind mpc: tune() runs its episodes");
  }
  const Reference& ref = grid.reference;
  const auto& cost_weights = config.tuning.cost_weights;
  const double total_bound = bound * grid.samples;
  RobotState state = initial_state(config.initial_pose);
  Heading heading = Heading::of(state.theta);
  ControllerMemory memory;
  double total = 0;
  for (int k = 0; k < grid.samples; ++k) {
    const TrackingError error = tracking_error(ref, k, state, heading.cos, heading.sin);
    const auto terms = cost_terms(ref, k, error, wheel_speeds(config.robot, state));
    double cost = cost_weights[0] * terms[0];  // the sample's, then the total (as the kernel)
    for (int i = 1; i < kCostTerms; ++i) cost += cost_weights[i] * terms[i];
    total += cost;
    if (total >= total_bound) return kInf;
    if (k + 1 == grid.samples) break;
    const Torques tau = control(config, weights, control_input(ref, k, state, error), memory);
    advance_sample(config.robot, state, heading, tau, config.sample_time, config.substeps, grid.disturbance, k);
    if (advances != nullptr) ++*advances;
    if (!is_finite(state)) return kInf;
  }
  return total / grid.samples;
}

}  // namespace cdnc
