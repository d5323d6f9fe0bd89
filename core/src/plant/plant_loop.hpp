#pragma once
// The sample loop of the real plant, shared by fixed-weight, open-loop and tuned runs: observe
// sample k, ask a policy for the torques, record the row, advance with the disturbance.

#include <optional>

#include "cdnc/plant/simulation.hpp"

namespace cdnc::detail {

//! Policy: std::optional<Torques>(int k, const RobotState&, const TrackingError&), the torques
//! requested at k before the actuator limit (applied here); an empty answer cancels the run.
//! OnSample: void(const Sample&). The result carries the scorecard of its rows. `plant` is the
//! real robot: config.robot, except in a study that varies the plant and not the controller.
template <class Policy, class OnSample>
SimulationResult run_real_plant(const Config& config, const RobotParams& plant, const RunGrid& grid,
                                int samples, Policy&& policy, OnSample&& on_sample) {
  SimulationResult result;
  result.samples.reserve(samples);
  const Reference& ref = grid.reference;
  RobotState state = initial_state(config.initial_pose);
  Heading heading = Heading::of(state.theta);  // carried, as the batch kernels do
  double total_cost = 0;
  for (int k = 0; k < samples; ++k) {
    const TrackingError error = tracking_error(ref, k, state, heading.cos, heading.sin);
    const WheelSpeeds wheels = wheel_speeds(plant, state);
    const std::optional<Torques> requested = policy(k, state, error);
    if (!requested) {
      result.outcome = Outcome::cancelled;
      break;
    }
    if (exceeds(*requested, config.controller.torque_limit)) ++result.saturated_samples;
    const Torques torques = saturate(*requested, config.controller.torque_limit);
    const Sample row{k * config.sample_time, state.x, state.y, state.theta, state.v, state.omega,
                     wheels.right, wheels.left, torques.right, torques.left, ref.x[k], ref.y[k],
                     ref.theta[k], error.x, error.y, error.theta,
                     sample_cost(cost_terms(ref, k, error, wheels))};
    result.samples.push_back(row);
    total_cost += row.cost;
    on_sample(row);
    if (k + 1 == samples) break;
    advance_sample(plant, state, heading, torques, config.sample_time, config.substeps,
                   grid.disturbance, k);
    if (!is_finite(state)) {
      result.outcome = Outcome::diverged;
      break;
    }
  }
  result.mse = result.samples.empty() ? 0.0 : total_cost / static_cast<double>(result.samples.size());
  result.metrics = scorecard(config, result.samples, result.saturated_samples);
  result.warnings = grid.warnings;
  return result;
}

}  // namespace cdnc::detail
