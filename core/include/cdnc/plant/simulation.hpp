#pragma once
// One run of the real plant (with disturbance) driven by fixed controller weights or by a list
// of open-loop torques, recorded one row a sample.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string_view>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/controllers/controller.hpp"
#include "cdnc/reference/feasibility.hpp"
#include "cdnc/reference/reference.hpp"
#include "cdnc/plant/robot.hpp"
#include "cdnc/controllers/scorecard.hpp"

namespace cdnc {

//! Row k: t_k, the real state at t_k, the reference at k, the errors, c(k), and the torques
//! computed at k (applied over [t_k, t_k + Ts) by an ideal actuator). PLANT.md adds what the
//! controller saw, m(k), and the torque the motors applied at t_k; a result reports those
//! columns only where the plant makes them differ (SimulationResult::measured_columns, …).
struct Sample {
  double t, x, y, theta, v, omega, wheel_right, wheel_left, tau_right, tau_left, x_ref, y_ref,
      theta_ref, e_x, e_y, e_theta, cost;
  double x_meas = 0, y_meas = 0, theta_meas = 0, v_meas = 0, omega_meas = 0;
  double tau_right_applied = 0, tau_left_applied = 0;
};

struct SampleColumn {
  std::string_view name;
  double Sample::*member;
};

//! The 17 columns of MODEL.md, by name, in their documented order.
inline constexpr std::array<SampleColumn, 17> kSampleColumns = {{
    {"t", &Sample::t},
    {"x", &Sample::x},
    {"y", &Sample::y},
    {"theta", &Sample::theta},
    {"v", &Sample::v},
    {"omega", &Sample::omega},
    {"wheel_right", &Sample::wheel_right},
    {"wheel_left", &Sample::wheel_left},
    {"tau_right", &Sample::tau_right},
    {"tau_left", &Sample::tau_left},
    {"x_ref", &Sample::x_ref},
    {"y_ref", &Sample::y_ref},
    {"theta_ref", &Sample::theta_ref},
    {"e_x", &Sample::e_x},
    {"e_y", &Sample::e_y},
    {"e_theta", &Sample::e_theta},
    {"cost", &Sample::cost},
}};

//! PLANT.md's measured columns m(k), when a sensing σ or latency is non-zero.
inline constexpr std::array<SampleColumn, 5> kMeasuredColumns = {{
    {"x_meas", &Sample::x_meas},
    {"y_meas", &Sample::y_meas},
    {"theta_meas", &Sample::theta_meas},
    {"v_meas", &Sample::v_meas},
    {"omega_meas", &Sample::omega_meas},
}};

//! PLANT.md's applied torque q(t_k), when an actuator latency or lag is non-zero.
inline constexpr std::array<SampleColumn, 2> kAppliedColumns = {{
    {"tau_right_applied", &Sample::tau_right_applied},
    {"tau_left_applied", &Sample::tau_left_applied},
}};

//! Which of PLANT.md's columns a run of this configuration reports.
struct PlantColumns {
  bool measured = false; ///< kMeasuredColumns
  bool applied = false;  ///< kAppliedColumns
};
PlantColumns plant_columns(const Config& config);

//! MODEL.md's columns, then those `extra` names, in their documented order.
std::vector<SampleColumn> sample_columns(PlantColumns extra);

//! A predicted position [m].
struct PlanPoint {
  double x = 0;
  double y = 0;
};

//! One sample's solution of controller.kind mpc (cdnc/mpc.hpp): what BASELINES.md's `plan` reports.
struct MpcPlan {
  double t = 0;                  ///< t_k of the sample it was solved at [s]
  double objective = 0;          ///< J at the solution
  int iterations = 0;            ///< solver iterations taken (0: the start was already optimal)
  std::vector<Torques> torques;  ///< u_0 … u_{H−1} [N·m], inside the box
  std::vector<PlanPoint> path;   ///< predicted positions at k+1 … k+H [m]
};

//! How a run ended. Not an error: bad input is a ConfigError before anything runs.
enum class Outcome {
  completed, ///< every sample was taken
  cancelled, ///< the cancellation flag was raised
  diverged,  ///< the state stopped being finite; the samples before it are kept
};

const char* to_string(Outcome outcome);

struct SimulationResult {
  std::vector<Sample> samples;
  double mse = 0; ///< eq. 21: mean of c(k) over the samples taken
  Outcome outcome = Outcome::completed;
  int saturated_samples = 0; ///< rows at which the requested torque exceeded the limit
  Metrics metrics;           ///< the scorecard of `samples`
  std::vector<Warning> warnings; ///< what the reference asks beyond the robot (RunGrid::warnings)
  std::vector<MpcPlan> plans; ///< kind mpc: each sample's plan, one per row; empty otherwise
  PlantColumns columns;       ///< which of PLANT.md's columns the rows carry
  long long plant_steps = 0;  ///< steps of the real plant taken (RK4 substeps, or MuJoCo steps)
};

//! Work every run of one configuration shares: the reference (with `extra` samples past the
//! end for prediction) and the disturbance table of the real plant.
struct RunGrid {
  Reference reference;
  std::vector<double> disturbance;
  int samples = 0; ///< N
  std::vector<Warning> warnings; ///< feasibility_warnings of the reference's N samples, and the plant's
};

RunGrid make_run_grid(const Config& config, int extra_reference_samples = 0);

//! Closed loop: the configured controller with these weights (the kind's length, else a
//! ConfigError for `weights`) drives the real plant for N samples. Kind mpc runs simulate_mpc
//! (cdnc/mpc.hpp) with these weights and config.controller.mpc, and keeps its plans.
SimulationResult simulate(const Config& config, const Weights& weights);
SimulationResult simulate(const Config& config, const RunGrid& grid, const Weights& weights);
//! The same with a real plant whose robot differs from config.robot (which the controller
//! keeps, e.g. in its dynamic inversion): a study's model mismatch.
SimulationResult simulate(const Config& config, const RunGrid& grid, const Weights& weights,
                          const RobotParams& plant);

//! Open loop: one [τ_r, τ_l] pair a sample (saturated at ±torque_limit like the controller's),
//! as many samples as pairs. Throws ConfigError (field `torques`) for more pairs than N.
SimulationResult simulate_open_loop(const Config& config, const std::vector<Torques>& torques);

//! One simulation as POST /api/simulate and `cdnc simulate` ask for it: a configuration plus
//! either `weights` (closed loop) or `torques` (open loop, [τ_r, τ_l] a sample).
struct SimulationRequest {
  Config config;
  std::optional<Weights> weights;
  std::optional<std::vector<Torques>> torques;
  //! Asked once a sample, before its torques: true ends the run there with Outcome::cancelled,
  //! the samples before it kept (a caller's deadline or shutdown). Empty: the run goes to its end.
  std::function<bool()> stop;
};

//! Runs a request: simulate(config, *weights) when it has weights, else
//! simulate_open_loop(config, *torques); either stops early when request.stop says so.
SimulationResult simulate(const SimulationRequest& request);

//! Weighted episode cost of a closed-loop run: Σ_k Σ_i cost_weights_i · term_i(k), stopping as
//! soon as it reaches `bound` (returns +∞ then, or when the state diverges). Adds the samples it
//! advanced the plant by to `*advances` if given.
double episode_cost(const Config& config, const RunGrid& grid, const Weights& weights,
                    double bound, std::uint64_t* advances = nullptr);

}  // namespace cdnc
