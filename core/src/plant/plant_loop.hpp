#pragma once
// The sample loop of the real plant, shared by fixed-weight, open-loop and tuned runs: measure
// sample k, ask a policy for the torques, record the row, advance the real plant (PLANT.md).

#include <optional>

#include "cdnc/plant/simulation.hpp"
#include "plant/real_plant.hpp"

namespace cdnc::detail {

//! Policy: std::optional<Torques>(int k, const RobotState&, const TrackingError&), the torques
//! requested at k before the actuator limit (applied here), from what the controller sees: the
//! measured state m(k) and its tracking error (PLANT.md); an empty answer cancels the run.
//! OnSample: void(const Sample&). Rows, costs and the scorecard are of the real state. `robot`
//! is the real robot: real_robot(config), except in a study that varies the plant's robot.
template <class Policy, class OnSample>
SimulationResult run_real_plant(const Config& config, const RobotParams& robot, const RunGrid& grid,
                                int samples, Policy&& policy, OnSample&& on_sample) {
  SimulationResult result;
  result.samples.reserve(samples);
  const Reference& ref = grid.reference;
  RealPlant plant(config, robot, grid);
  result.columns = {plant.reports_measurement(), plant.reports_applied()};
  // c(k) compares the wheels that turn with the reference's wheel speeds for those wheels.
  std::optional<Reference> own;
  const Reference& scored = scoring_reference(ref, config.robot, robot, own);
  double total_cost = 0;
  for (int k = 0; k < samples; ++k) {
    const RobotState& state = plant.state();
    const TrackingError error = tracking_error(ref, k, state, plant.heading().cos, plant.heading().sin);
    const WheelSpeeds wheels = wheel_speeds(robot, state);
    const Measurement seen = plant.measure(k);
    const TrackingError seen_error =
        result.columns.measured ? tracking_error(ref, k, seen.state, seen.heading.cos, seen.heading.sin) : error;
    const std::optional<Torques> requested = policy(k, seen.state, seen_error);
    if (!requested) {
      result.outcome = Outcome::cancelled;
      break;
    }
    if (exceeds(*requested, config.controller.torque_limit)) ++result.saturated_samples;
    const Torques torques = saturate(*requested, config.controller.torque_limit);
    plant.command(torques);
    Sample row{k * config.sample_time, state.x, state.y, state.theta, state.v, state.omega,
               wheels.right, wheels.left, torques.right, torques.left, ref.x[k], ref.y[k],
               ref.theta[k], error.x, error.y, error.theta,
               sample_cost(cost_terms(scored, k, error, wheels))};
    row.x_meas = seen.state.x;
    row.y_meas = seen.state.y;
    row.theta_meas = seen.state.theta;
    row.v_meas = seen.state.v;
    row.omega_meas = seen.state.omega;
    const Torques applied = plant.applied();
    row.tau_right_applied = applied.right;
    row.tau_left_applied = applied.left;
    result.samples.push_back(row);
    total_cost += row.cost;
    on_sample(row);
    if (k + 1 == samples) break;
    if (!plant.advance(k)) {
      result.outcome = Outcome::diverged;
      break;
    }
  }
  result.plant_steps = plant.steps();
  result.mse = result.samples.empty() ? 0.0 : total_cost / static_cast<double>(result.samples.size());
  result.metrics = scorecard(config, result.samples, result.saturated_samples);
  result.warnings = grid.warnings;
  return result;
}

}  // namespace cdnc::detail
