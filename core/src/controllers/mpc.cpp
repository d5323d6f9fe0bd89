#include "cdnc/controllers/mpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include <Eigen/Cholesky>

#include "cdnc/controllers/controller.hpp"
#include "format_number.hpp"
#include "plant/plant_loop.hpp"

namespace cdnc {
namespace {

constexpr int kResidualsPerStage = 5;  // e_x, e_y, e_θ, right and left wheel
constexpr int kTerminalResiduals = 2;  // e_x, e_y at k+H

using detail::format;

//! A weight inside its box; `index` is its place in the kind's weight vector.
void require_weight(int index, const char* name, double value, double upper) {
  if (!(value >= 0 && value <= upper)) {
    const std::string field = "weights[" + std::to_string(index) + "]";
    throw ConfigError(field, field + " (" + name + ") must be between 0 and " + format(upper) +
                                 ", got " + format(value));
  }
}

}  // namespace

void validate(const MpcParams& p) {
  // The weights' boxes are BASELINES.md's PSO boxes: a weight outside them is not a tuning.
  require_weight(0, "q_x", p.q_x, 1000);
  require_weight(1, "q_y", p.q_y, 1000);
  require_weight(2, "q_theta", p.q_theta, 1000);
  require_weight(3, "q_w", p.q_w, 100);
  require_weight(4, "q_T", p.q_terminal, 10000);
  validate(MpcSettings{p.discount, p.max_iterations, p.tolerance});
}

Weights mpc_weights(const MpcParams& p) {
  return {p.q_x, p.q_y, p.q_theta, p.q_w, p.q_terminal};
}

MpcParams mpc_params(const Weights& w, const MpcSettings& settings) {
  MpcParams p;
  p.discount = settings.discount;
  p.max_iterations = settings.max_iterations;
  p.tolerance = settings.tolerance;
  return mpc_params(w, p);
}

MpcParams mpc_params(const Weights& w, const MpcParams& settings) {
  if (w.size() != kMpcWeightCount) {
    throw ConfigError("weights", "weights must have 5 values for controller.kind mpc, got " +
                                     std::to_string(w.size()));
  }
  MpcParams p = settings;
  p.q_x = w[0];
  p.q_y = w[1];
  p.q_theta = w[2];
  p.q_w = w[3];
  p.q_terminal = w[4];
  return p;
}

void shift(std::vector<Torques>& torques) {
  if (torques.empty()) return;
  std::rotate(torques.begin(), torques.begin() + 1, torques.end());
  torques.back() = torques[torques.size() - (torques.size() > 1 ? 2 : 1)];
}

// The tangent of PredictionModel::advance. With d = 0 and the torques held, a substep's RK4
// stages see v and ω ramp linearly (v̇ = a, ω̇ = α), so its stage headings are
// θ2 = θ + hω/2, θ3 = θ + hω_m/2, θ4 = θ + hω_m with ω_m = ω + hα/2, and
//   x' = x + h/6 (v cos θ + 2 v_2 (cos θ2 + cos θ3) + v_4 cos θ4),  v_2 = v + ha/2, v_4 = v + ha
// (y' alike with sin), θ' = θ + hω_m, v' = v_4, ω' = ω + hα; then the wheel clamp. Differentiating
// these expressions substep by substep (forward mode) gives the sample's exact Jacobian; the
// state itself is then advanced by the model, so values are the model's bit for bit.
SampleJacobian advance_with_jacobian(const PredictionModel& m, RobotState& state, Heading& heading,
                                     Torques tau) {
  const double h = m.h;
  const double a = (tau.right + tau.left) * m.accel_per_torque;
  const double alpha = (tau.right - tau.left) * m.alpha_per_torque;
  // d(a, α)/d(τ_r, τ_l)
  const double da = m.accel_per_torque, dalpha = m.alpha_per_torque;

  SampleJacobian jac = SampleJacobian::Zero();
  jac.leftCols<5>().setIdentity();
  double x = state.x, y = state.y, theta = state.theta, v = state.v, omega = state.omega;
  double c1 = heading.cos, s1 = heading.sin;
  Eigen::Matrix<double, 5, 5> ds;  // d(substep's end) / d(its start)
  Eigen::Matrix<double, 5, 2> dq;  // d(substep's end) / d(a, α)
  for (int j = 0; j < m.substeps; ++j) {
    const double omega_mid = omega + h / 2 * alpha;
    const double t2 = theta + h / 2 * omega, t3 = theta + h / 2 * omega_mid, t4 = theta + h * omega_mid;
    const double c2 = std::cos(t2), s2 = std::sin(t2);
    const double c3 = std::cos(t3), s3 = std::sin(t3);
    const double c4 = std::cos(t4), s4 = std::sin(t4);
    const double v2 = v + h / 2 * a, v4 = v + h * a;
    const double dx = h / 6 * (v * c1 + 2 * v2 * (c2 + c3) + v4 * c4);
    const double dy = h / 6 * (v * s1 + 2 * v2 * (s2 + s3) + v4 * s4);
    const double h6 = h / 6;
    ds << 1, 0, -dy, h6 * (c1 + 2 * (c2 + c3) + c4), -h6 * h * (v2 * (s2 + s3) + v4 * s4),  //
        0, 1, dx, h6 * (s1 + 2 * (s2 + s3) + s4), h6 * h * (v2 * (c2 + c3) + v4 * c4),       //
        0, 0, 1, 0, h,                                                                        //
        0, 0, 0, 1, 0,                                                                        //
        0, 0, 0, 0, 1;
    dq << h6 * h * (c2 + c3 + c4), -h6 * h * h * (v2 * s3 / 2 + v4 * s4 / 2),  //
        h6 * h * (s2 + s3 + s4), h6 * h * h * (v2 * c3 / 2 + v4 * c4 / 2),      //
        0, h * h / 2,                                                           //
        h, 0,                                                                   //
        0, h;
    const SampleJacobian prev = jac;
    jac.noalias() = ds * prev;
    // (a, α) depend on the torques only: columns 5, 6.
    Eigen::Matrix<double, 2, 2> dtau;
    dtau << da, da, dalpha, -dalpha;
    jac.rightCols<2>().noalias() += dq * dtau;

    x += dx;
    y += dy;
    theta += h * omega_mid;
    v = v4;
    omega += h * alpha;
    c1 = c4;
    s1 = s4;

    // The wheel clamp (clamp_wheels of prediction_lanes.hpp): a wheel beyond the limit is set
    // to it, so its speed no longer depends on anything; v and ω are rebuilt from the wheels.
    const double right = (v + omega * m.half_track) * m.inv_radius;
    const double left = (v - omega * m.half_track) * m.inv_radius;
    const double max = m.max_wheel_speed;
    if (std::abs(right) > max || std::abs(left) > max) {
      const bool right_free = std::abs(right) <= max, left_free = std::abs(left) <= max;
      const double rc = std::clamp(right, -max, max), lc = std::clamp(left, -max, max);
      // d(wheel)/d(v, ω) for a free wheel, 0 for a clamped one
      const double r_v = right_free ? m.inv_radius : 0, r_w = right_free ? m.half_track * m.inv_radius : 0;
      const double l_v = left_free ? m.inv_radius : 0, l_w = left_free ? -m.half_track * m.inv_radius : 0;
      Eigen::Matrix<double, 2, 2> k;
      k << m.half_radius * (r_v + l_v), m.half_radius * (r_w + l_w),
          m.radius_over_track * (r_v - l_v), m.radius_over_track * (r_w - l_w);
      const Eigen::Matrix<double, 2, 7> rows = jac.bottomRows<2>();
      jac.bottomRows<2>().noalias() = k * rows;
      v = m.half_radius * (rc + lc);
      omega = m.radius_over_track * (rc - lc);
    }
  }
  m.advance(state, heading, tau);
  return jac;
}

MpcSolver::MpcSolver(const Config& config, const MpcParams& params)
    : model_(config.robot, config.sample_time, config.substeps),
      robot_(config.robot),
      sample_time_(config.sample_time),
      params_(params),
      horizon_(config.tuning.horizon),
      limit_(config.controller.torque_limit) {
  const int n = 2 * horizon_;
  const int rows = kResidualsPerStage * horizon_ + kTerminalResiduals;
  u_.setZero(n);
  trial_.setZero(n);
  gradient_.setZero(n);
  step_.setZero(n);
  scaled_.setZero(n);
  residual_.setZero(rows);
  jacobian_.setZero(rows, n);
  normal_.setZero(n, n);
  sensitivity_.setZero(5, n);
  free_.assign(n, 1);
  stage_weight_.resize(horizon_);
  double w = 1;
  for (int j = 0; j < horizon_; ++j, w *= params_.discount) stage_weight_[j] = w;
  path_.resize(horizon_);
}

// The residuals r with J = |r|²: per predicted sample j, sqrt(γ^(j−1)) times
// (√q_x e_x, √q_y e_y, √q_θ e_θ, √q_w (ω_rr − ω_R), √q_w (ω_rl − ω_L)); then √q_T (e_x, e_y)
// at k+H. `jacobian`: also d r / d U, from the forward sensitivities of the states.
template <bool kJacobian>
double MpcSolver::pass(const Reference& ref, int k, const RobotState& start, const Eigen::VectorXd& u) {
  const double sx = std::sqrt(params_.q_x), sy = std::sqrt(params_.q_y);
  const double st = std::sqrt(params_.q_theta), sw = std::sqrt(params_.q_w);
  const double sT = std::sqrt(params_.q_terminal);
  predicted_samples_ += static_cast<std::uint64_t>(horizon_);
  RobotState s = start;
  Heading heading = Heading::of(s.theta);
  if constexpr (kJacobian) sensitivity_.setZero();
  for (int j = 0; j < horizon_; ++j) {
    const Torques tau{u[2 * j], u[2 * j + 1]};
    if constexpr (kJacobian) {
      const SampleJacobian jac = advance_with_jacobian(model_, s, heading, tau);
      // S_{j+1} = A_j S_j + [0 … B_j … 0]: only the first 2(j+1) columns are nonzero.
      // Column by column, through a fixed-size temporary: no allocation.
      const int cols = 2 * j;
      for (int c = 0; c < cols; ++c) {
        const Eigen::Matrix<double, 5, 1> before = sensitivity_.col(c);
        sensitivity_.col(c).noalias() = jac.leftCols<5>() * before;
      }
      sensitivity_.middleCols<2>(cols) = jac.rightCols<2>();
    } else {
      model_.advance(s, heading, tau);
    }
    const int i = k + j + 1;
    const TrackingError e = tracking_error(ref, i, s, heading.cos, heading.sin);
    const WheelSpeeds wheels = wheel_speeds(robot_, s);
    const double w = std::sqrt(stage_weight_[j]);
    const int row = kResidualsPerStage * j;
    residual_[row] = w * sx * e.x;
    residual_[row + 1] = w * sy * e.y;
    residual_[row + 2] = w * st * e.theta;
    residual_[row + 3] = w * sw * (ref.wheel_right[i] - wheels.right);
    residual_[row + 4] = w * sw * (ref.wheel_left[i] - wheels.left);
    path_[j] = {s.x, s.y};
    if constexpr (kJacobian) {
      // d(e_x, e_y, e_θ, ω_rr − ω_R, ω_rl − ω_L) / d(x, y, θ, v, ω): eqs. 8–10 and the wheels.
      const double c = heading.cos, sn = heading.sin;
      const double ir = 1 / robot_.wheel_radius, hl = robot_.track_width / 2 * ir;
      Eigen::Matrix<double, 5, 5> g;
      g << -c, -sn, e.y, 0, 0,  //
          sn, -c, -e.x, 0, 0,   //
          0, 0, -1, 0, 0,       //
          0, 0, 0, -ir, -hl,    //
          0, 0, 0, -ir, hl;
      g.row(0) *= w * sx;
      g.row(1) *= w * sy;
      g.row(2) *= w * st;
      g.row(3) *= w * sw;
      g.row(4) *= w * sw;
      const int cols = 2 * (j + 1);
      jacobian_.block(row, 0, 5, cols).noalias() = g * sensitivity_.leftCols(cols);
      if (j + 1 == horizon_) {
        const int t = kResidualsPerStage * horizon_;
        Eigen::Matrix<double, 2, 5> gt;
        gt << -c, -sn, e.y, 0, 0,  //
            sn, -c, -e.x, 0, 0;
        jacobian_.block(t, 0, 2, cols).noalias() = sT * gt * sensitivity_.leftCols(cols);
      }
    }
    if (j + 1 == horizon_) {
      const int t = kResidualsPerStage * horizon_;
      residual_[t] = sT * e.x;
      residual_[t + 1] = sT * e.y;
    }
  }
  return residual_.squaredNorm();
}

double MpcSolver::objective(const Reference& ref, int k, const RobotState& state,
                            const std::vector<Torques>& torques, Eigen::VectorXd* gradient) {
  for (int j = 0; j < horizon_; ++j) {
    trial_[2 * j] = torques[j].right;
    trial_[2 * j + 1] = torques[j].left;
  }
  if (gradient == nullptr) return pass<false>(ref, k, state, trial_);
  const double j = pass<true>(ref, k, state, trial_);
  *gradient = 2 * jacobian_.transpose() * residual_;
  return j;
}

// Projected Gauss–Newton (Bertsekas' projected Newton with the Gauss–Newton Hessian JᵀJ): the
// variables at a bound whose gradient pushes outward are held there, the others take the
// Gauss–Newton step of the reduced problem, and the step is projected back onto the box and
// halved until J falls by a sufficient amount (Armijo along the projection arc). If no step of
// that direction lowers J, a scaled projected-gradient step is tried before giving up: then no
// feasible descent is left to find.
void MpcSolver::solve(const Reference& ref, int k, const RobotState& state, MpcPlan& plan) {
  const int n = 2 * horizon_;
  plan.torques.resize(horizon_);
  for (int j = 0; j < horizon_; ++j) {
    u_[2 * j] = std::clamp(plan.torques[j].right, -limit_, limit_);
    u_[2 * j + 1] = std::clamp(plan.torques[j].left, -limit_, limit_);
  }
  double cost = pass<false>(ref, k, state, u_);
  int iterations = 0;
  // A little Levenberg–Marquardt damping keeps the reduced JᵀJ positive definite when a
  // weight is zero or a clamped wheel makes a torque's column vanish.
  constexpr double kDamping = 1e-10;
  const double bound_slack = 1e-12 * limit_;
  while (iterations < params_.max_iterations) {
    ++iterations;
    pass<true>(ref, k, state, u_);
    gradient_.noalias() = jacobian_.transpose() * residual_;  // half of dJ/dU
    normal_.noalias() = jacobian_.transpose() * jacobian_;
    bool any_free = false;
    for (int i = 0; i < n; ++i) {
      const bool held = (u_[i] <= -limit_ + bound_slack && gradient_[i] > 0) ||
                        (u_[i] >= limit_ - bound_slack && gradient_[i] < 0);
      free_[i] = held ? 0 : 1;
      any_free = any_free || !held;
    }
    if (!any_free) break;  // every variable pinned at the bound it is pushed against
    for (int i = 0; i < n; ++i) {
      scaled_[i] = normal_(i, i);
      if (!free_[i]) {
        normal_.row(i).setZero();
        normal_.col(i).setZero();
        normal_(i, i) = 1;
        step_[i] = 0;
      } else {
        normal_(i, i) += kDamping * normal_(i, i) + 1e-14;
        step_[i] = -gradient_[i];
      }
    }
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(normal_);
    if (llt.info() == Eigen::Success) llt.solveInPlace(step_);

    double accepted = cost;
    bool improved = false;
    for (int attempt = 0; attempt < 2 && !improved; ++attempt) {
      if (attempt == 1) {  // projected gradient, scaled by the Gauss–Newton diagonal
        for (int i = 0; i < n; ++i) {
          step_[i] = free_[i] ? -gradient_[i] / std::max(scaled_[i], 1e-12) : 0;
        }
      }
      double alpha = 1;
      for (int halving = 0; halving < 40; ++halving, alpha /= 2) {
        double predicted = 0;  // dJ·(trial − u) ≤ 0 for a descent step
        for (int i = 0; i < n; ++i) {
          trial_[i] = std::clamp(u_[i] + alpha * step_[i], -limit_, limit_);
          predicted += 2 * gradient_[i] * (trial_[i] - u_[i]);
        }
        if (!(predicted < 0)) break;  // the step no longer moves U (or not downhill)
        const double trial_cost = pass<false>(ref, k, state, trial_);
        if (trial_cost <= cost + 1e-4 * predicted) {
          accepted = trial_cost;
          improved = true;
          break;
        }
      }
    }
    if (!improved) break;
    u_.swap(trial_);
    const double decrease = cost - accepted;
    cost = accepted;
    if (decrease < params_.tolerance * std::max(1.0, cost + decrease)) break;
  }
  cost = pass<false>(ref, k, state, u_);  // the solution's J and path (residual_, path_)
  plan.t = k * sample_time_;
  plan.objective = cost;
  plan.iterations = iterations;
  for (int j = 0; j < horizon_; ++j) plan.torques[j] = {u_[2 * j], u_[2 * j + 1]};
  plan.path.assign(path_.begin(), path_.end());
}

MpcRunResult simulate_mpc(const Config& config, const MpcParams& params, const MpcRunHooks& hooks) {
  return simulate_mpc(config, params, real_robot(config), hooks);
}

MpcRunResult simulate_mpc(const Config& config, const MpcParams& params, const RobotParams& plant,
                          const MpcRunHooks& hooks) {
  validate(config);
  validate(params);
  const int horizon = config.tuning.horizon;
  const RunGrid grid = make_run_grid(config, horizon);  // the reference runs H samples past N
  MpcSolver solver(config, params);
  MpcRunResult out;
  out.plans.reserve(grid.samples);
  out.solve_seconds.reserve(grid.samples);
  MpcPlan plan;
  plan.torques.assign(horizon, Torques{});  // the first solve starts from zero torques
  out.run = detail::run_real_plant(
      config, plant, grid, grid.samples,
      [&](int k, const RobotState& state, const TrackingError&) -> std::optional<Torques> {
        if (hooks.cancel != nullptr && hooks.cancel->load(std::memory_order_relaxed)) return std::nullopt;
        if (hooks.stop && hooks.stop()) return std::nullopt;
        const auto start = std::chrono::steady_clock::now();
        solver.solve(grid.reference, k, state, plan);
        const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
        out.plans.push_back(plan);
        out.solve_seconds.push_back(took.count());
        const Torques applied = plan.torques.front();  // inside the box: never saturated
        shift(plan.torques);
        return applied;
      },
      [&](const Sample& row) {
        if (hooks.on_sample) hooks.on_sample(row, out.plans.back(), out.solve_seconds.back());
      });
  out.predicted_samples = solver.predicted_samples();
  return out;
}

}  // namespace cdnc
