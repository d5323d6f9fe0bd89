#pragma once
// Nonlinear model-predictive control of the torques (BASELINES.md, `mpc`): at sample k, from the
// measured state, minimise over U = (u_0 … u_{H−1}), u_j = (τ_r, τ_l) ∈ [−τ_max, τ_max]²,
//
//   J(U) = Σ_{j=1..H} γ^(j−1) ℓ(k+j) + q_T (e_x(k+H)² + e_y(k+H)²)
//   ℓ    = q_x e_x² + q_y e_y² + q_θ e_θ² + q_w ((ω_rr − ω_R)² + (ω_rl − ω_L)²)
//
// on the disturbance-free prediction model (cdnc/prediction.hpp), and apply u_0 for one sample.
// The solver is a projected Gauss–Newton method on J's residual form (J is a sum of squares, the
// constraints a box) with exact derivatives: forward sensitivities through every RK4 substep and
// the wheel clamp. No finite differences, no randomness: the same inputs give the same bits.

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "cdnc/config.hpp"
#include "cdnc/plant/prediction.hpp"
#include "cdnc/reference/reference.hpp"
#include "cdnc/plant/robot.hpp"
#include "cdnc/plant/simulation.hpp"

namespace cdnc {

//! The number of MPC weights (q_x, q_y, q_θ, q_w, q_T), the kind's parameter vector.
inline constexpr int kMpcWeightCount = 5;

//! The weights of J and the solver's settings. BASELINES.md's default weights (1, 1, 1, 1, 0)
//! make ℓ eq. 21's cost c; these defaults are the scorecard's choice instead (docs/controllers.md,
//! "MPC"): on the default configuration they give MSE 0.170 and 1.50 cm RMS position after 10 s
//! where eq. 21's weights give 0.136 and 12.8 cm. The position weights buy the path; the MSE they
//! cost is spent in the first 10 s only (after it their c(k) is lower than eq. 21's weights').
struct MpcParams {
  double q_x = 40;         ///< along-track error weight [1/m²], box [0, 1000]
  double q_y = 20;         ///< cross-track error weight [1/m²], box [0, 1000]
  double q_theta = 0;      ///< heading error weight [1/rad²], box [0, 1000]
  double q_w = 1;          ///< wheel-speed error weight [s²/rad²], box [0, 100]
  double q_terminal = 0;   ///< q_T, position error at k+H [1/m²], box [0, 10000]
  double discount = 1;     ///< γ: predicted sample j counts γ^(j−1), (0, 1] [1]
  int max_iterations = 50; ///< solver iterations per sample, 1 … 1000
  double tolerance = 1e-8; ///< stop when an iteration lowers J by less than tolerance·max(1, J)
};

//! Throws ConfigError for the first field out of range: `weights[i]` for a weight outside its
//! box (the message names it, q_x … q_T), `controller.mpc.discount`, `controller.mpc.max_iterations`,
//! `controller.mpc.tolerance`.
void validate(const MpcParams& params);

//! The five weights in the kind's order (q_x, q_y, q_θ, q_w, q_T), and back: `settings` gives
//! discount, max_iterations and tolerance. Throws ConfigError(`weights`) unless there are five.
Weights mpc_weights(const MpcParams& params);
MpcParams mpc_params(const Weights& weights, const MpcParams& settings = {});
MpcParams mpc_params(const Weights& weights, const MpcSettings& settings);

//! The warm start for the next sample: u_1 … u_{H−1}, then u_{H−1} repeated (in place).
//! An empty plan stays empty.
void shift(std::vector<Torques>& torques);

//! Exact derivative of one sample of PredictionModel::advance: advances `state` (and its
//! heading) like the model does and returns d(x, y, θ, v, ω at k+1) / d(x, y, θ, v, ω at k,
//! τ_r, τ_l) by forward sensitivities through each RK4 substep and its wheel clamp (a clamped
//! wheel's speed has derivative 0). The values agree with advance() to rounding.
using SampleJacobian = Eigen::Matrix<double, 5, 7>;
SampleJacobian advance_with_jacobian(const PredictionModel& model, RobotState& state,
                                     Heading& heading, Torques torques);

//! The solver for one configuration, with a workspace sized for its horizon once, so that a
//! solve does not allocate. Not thread-safe: one per thread.
class MpcSolver {
 public:
  //! Prediction model from config.robot, sample_time and substeps; H = config.tuning.horizon;
  //! the box is ±config.controller.torque_limit. `params` must be valid (validate()).
  MpcSolver(const Config& config, const MpcParams& params);

  int horizon() const { return horizon_; }

  //! Samples the prediction model has advanced in all solves and objective() calls so far
  //! (H per pass over the horizon): the solver's share of a run's work.
  std::uint64_t predicted_samples() const { return predicted_samples_; }

  //! Solves at sample k from `state`; `reference` must hold samples k … k+H. `plan.torques`
  //! holds the warm start on entry (H pairs; projected onto the box, or zeros if empty) and
  //! the solution on exit, with the rest of the plan filled in.
  void solve(const Reference& reference, int k, const RobotState& state, MpcPlan& plan);

  //! J(U) for U = `torques` (H pairs, taken as they are), and its gradient dJ/dU in the order
  //! τ_r(0), τ_l(0), τ_r(1), … if `gradient` is given (resized to 2H).
  double objective(const Reference& reference, int k, const RobotState& state,
                   const std::vector<Torques>& torques, Eigen::VectorXd* gradient = nullptr);

 private:
  //! Fills residual_ (J = |residual_|²) and path_ for U = `u`; with kJacobian also jacobian_.
  template <bool kJacobian>
  double pass(const Reference& reference, int k, const RobotState& state, const Eigen::VectorXd& u);

  PredictionModel model_;
  RobotParams robot_;
  double sample_time_;
  MpcParams params_;
  int horizon_;
  double limit_;
  // Workspace: U, the trial point, the residual vector and its Jacobian, the normal equations.
  Eigen::VectorXd u_, trial_, residual_, gradient_, step_, scaled_;
  Eigen::MatrixXd jacobian_, normal_;
  Eigen::Matrix<double, 5, Eigen::Dynamic> sensitivity_;
  std::vector<char> free_;            ///< per variable: not held at a bound
  std::vector<double> stage_weight_;  ///< γ^(j−1)
  std::vector<PlanPoint> path_;       ///< of the last evaluate()
  std::uint64_t predicted_samples_ = 0;
};

//! A whole MPC run: the closed loop's rows, mse and scorecard as simulate() gives them, and the
//! plan of every sample taken. `solve_seconds` (wall time of each solve) is the only part that
//! is not deterministic.
struct MpcRunResult {
  SimulationResult run;
  std::vector<MpcPlan> plans;
  std::vector<double> solve_seconds;
  std::uint64_t predicted_samples = 0;  ///< MpcSolver::predicted_samples() of the run
};

//! Hooks of a run, both optional: `on_sample` sees each row with its plan and solve time as it
//! is taken; raising `*cancel` stops the run (outcome cancelled, the rows so far kept).
struct MpcRunHooks {
  std::function<void(const Sample&, const MpcPlan&, double solve_seconds)> on_sample;
  const std::atomic<bool>* cancel = nullptr;
  //! Asked once a sample besides `cancel`: true cancels the run there (a caller's deadline).
  std::function<bool()> stop;
};

//! Closed loop: MPC with `params` (H = config.tuning.horizon) drives the real plant (with the
//! disturbance) for N samples; the first solve starts from zero torques, each later one from the
//! last plan shifted. Validates config and params (ConfigError).
MpcRunResult simulate_mpc(const Config& config, const MpcParams& params,
                          const MpcRunHooks& hooks = {});
//! The same with a real plant whose robot differs from config.robot (which the prediction
//! model keeps): a study's model mismatch, or a tuned run's TuningOptions::plant_robot.
MpcRunResult simulate_mpc(const Config& config, const MpcParams& params, const RobotParams& plant,
                          const MpcRunHooks& hooks = {});

}  // namespace cdnc
