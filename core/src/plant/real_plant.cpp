#include "plant/real_plant.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "plant/mujoco_engine.hpp"

namespace cdnc::detail {
namespace {

//! n = round(value / step): validate() has checked that the value is on the grid.
long long grid_steps(double value, double step) { return std::llround(value / step); }

//! One RK4 substep of MODEL.md's plant whose torque varies within it: each stage reads the
//! lagged torque at its own time (t_s, t_s + h/2, t_s + h), as PLANT.md asks. The textbook
//! stages (robot.cpp's rk4_substep), the wheel clamp after the substep.
void staged_substep(const RobotParams& robot, RobotState& s, Torques start, Torques mid, Torques end,
                    double h, double d0, double d_mid, double d_end) {
  const auto accel = [&](Torques q) { return (q.right + q.left) / (robot.mass * robot.wheel_radius); };
  const auto alpha = [&](Torques q) {
    return robot.track_width * (q.right - q.left) / (2 * robot.wheel_radius * robot.inertia);
  };
  const double a1 = accel(start), a2 = accel(mid), a4 = accel(end);
  const double b1 = alpha(start), b2 = alpha(mid), b4 = alpha(end);
  struct D {
    double x, y, theta, v, omega;
  };
  const auto slope = [](double theta, double v, double omega, double a, double b, double d) {
    return D{(v + d) * std::cos(theta), (v + d) * std::sin(theta), omega + d, a, b};
  };
  const D k1 = slope(s.theta, s.v, s.omega, a1, b1, d0);
  const D k2 = slope(s.theta + h / 2 * k1.theta, s.v + h / 2 * k1.v, s.omega + h / 2 * k1.omega, a2, b2, d_mid);
  const D k3 = slope(s.theta + h / 2 * k2.theta, s.v + h / 2 * k2.v, s.omega + h / 2 * k2.omega, a2, b2, d_mid);
  const D k4 = slope(s.theta + h * k3.theta, s.v + h * k3.v, s.omega + h * k3.omega, a4, b4, d_end);
  s.x += h / 6 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x);
  s.y += h / 6 * (k1.y + 2 * k2.y + 2 * k3.y + k4.y);
  s.theta += h / 6 * (k1.theta + 2 * k2.theta + 2 * k3.theta + k4.theta);
  s.v += h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v);
  s.omega += h / 6 * (k1.omega + 2 * k2.omega + 2 * k3.omega + k4.omega);
  clamp_wheel_speeds(robot, s);
}

//! q(t_s + dt) of q̇ = (u − q)/T from q(t_s), exactly.
Torques lagged(Torques q, Torques u, double decay) {
  return {u.right + (q.right - u.right) * decay, u.left + (q.left - u.left) * decay};
}

}  // namespace

const Reference& scoring_reference(const Reference& reference, const RobotParams& nominal,
                                   const RobotParams& real, std::optional<Reference>& own) {
  if (real.wheel_radius == nominal.wheel_radius && real.track_width == nominal.track_width) return reference;
  own = reference;
  const double half_track = real.track_width / 2;  // reference_steps.cpp's arithmetic
  for (std::size_t k = 0; k < own->wheel_right.size(); ++k) {
    own->wheel_right[k] = (own->v[k] + own->omega[k] * half_track) / real.wheel_radius;
    own->wheel_left[k] = (own->v[k] - own->omega[k] * half_track) / real.wheel_radius;
  }
  return *own;
}

void append_plant_warnings(const Config& config, std::vector<Warning>& warnings) {
  if (config.plant.engine == PlantEngine::mujoco && config.disturbance.amplitude != 0) {
    warnings.push_back({"disturbance.amplitude",
                        "disturbance.amplitude is not applied on plant.engine mujoco: MODEL.md's "
                        "disturbance acts on the kinematics and has no physical counterpart there"});
  }
}

RealPlant::RealPlant(const Config& config, const RobotParams& robot, const RunGrid& grid)
    : config_(config),
      robot_(robot),
      constants_(robot),
      steps_per_sample_(config.plant.engine == PlantEngine::mujoco
                            ? static_cast<int>(grid_steps(config.sample_time, config.plant.mujoco.timestep))
                            : plant_substeps(config)),
      step_length_(config.plant.engine == PlantEngine::mujoco ? config.plant.mujoco.timestep
                                                              : config.sample_time / steps_per_sample_),
      state_(initial_state(config.initial_pose)),
      heading_(Heading::of(state_.theta)),
      noise_(config.plant.sensing.seed) {
  const PlantParams& p = config.plant;
  if (p.engine == PlantEngine::model) {
    if (steps_per_sample_ == config.substeps) {
      disturbance_ = grid.disturbance.data();
    } else {
      own_disturbance_ = disturbance_table(config.disturbance, config.sample_time, steps_per_sample_, grid.samples);
      disturbance_ = own_disturbance_.data();
    }
  } else {
    mujoco_ = std::make_unique<MujocoEngine>(robot_, p.mujoco, config.initial_pose);
  }
  const SensingParams& s = p.sensing;
  if (s.latency > 0) sensing_delay_ = grid_steps(s.latency, step_length_);
  measured_ = sensing_delay_ > 0 || s.position_noise > 0 || s.heading_noise > 0 || s.velocity_noise > 0;
  // The ring and the delay line only where a latency needs them: a run of MODEL.md's plant
  // allocates nothing but its result.
  if (sensing_delay_ > 0) history_.assign(static_cast<std::size_t>(sensing_delay_) + 1, Measurement{state_, heading_});
  if (p.actuator.latency > 0) actuator_delay_ = grid_steps(p.actuator.latency, step_length_);
  delayed_ = actuator_delay_ > 0;
  lagged_ = p.actuator.time_constant > 0;
  if (delayed_) commands_.reserve(static_cast<std::size_t>(grid.samples));
}

RealPlant::~RealPlant() = default;

Measurement RealPlant::measure(int k) {
  const long long now = static_cast<long long>(k) * steps_per_sample_;
  if (!measured_) return {state_, heading_};
  const long long seen = std::max(0LL, now - sensing_delay_);
  Measurement m = sensing_delay_ == 0
                      ? Measurement{state_, heading_}
                      : history_[static_cast<std::size_t>(seen % static_cast<long long>(history_.size()))];
  const SensingParams& s = config_.plant.sensing;
  // One stream for the run, one draw a channel whose σ is non-zero, in the order x, y, θ, v, ω.
  const auto noisy = [&](double& value, double sigma) {
    if (sigma > 0) value += sigma * noise_.standard_normal();
  };
  noisy(m.state.x, s.position_noise);
  noisy(m.state.y, s.position_noise);
  noisy(m.state.theta, s.heading_noise);
  noisy(m.state.v, s.velocity_noise);
  noisy(m.state.omega, s.velocity_noise);
  if (s.heading_noise > 0) m.heading = Heading::of(m.state.theta);
  return m;
}

void RealPlant::command(Torques torques) {
  last_command_ = torques;
  if (delayed_) commands_.push_back(torques);
}

Torques RealPlant::command_at(long long step) const {
  // u(t) = τ(j) for the largest j with t_j + latency ≤ t; nothing has arrived before t_0 + latency.
  if (!delayed_) return last_command_;
  if (step < actuator_delay_) return {};
  const long long j = (step - actuator_delay_) / steps_per_sample_;
  return commands_[static_cast<std::size_t>(j)];
}

Torques RealPlant::applied() const { return lagged_ ? lag_ : command_at(step_); }

void RealPlant::remember() {
  if (sensing_delay_ > 0) {
    history_[static_cast<std::size_t>(step_ % static_cast<long long>(history_.size()))] = {state_, heading_};
  }
}

void RealPlant::step_model(Torques u, int k, int j) {
  const double h = step_length_;
  const double* d = disturbance_ + 3 * (static_cast<std::size_t>(k) * steps_per_sample_ + j);
  if (!lagged_) {
    // u held over the step: the kernels' own substep (plant_lanes.hpp), so that a plant with
    // nothing but a mismatched robot or a sensor integrates exactly as MODEL.md's.
    using Real = lanes::Real<1>;
    LaneState<1> lane{Real{state_.x}, Real{state_.y}, Real{state_.theta}, Real{state_.v},
                      Real{state_.omega}, Real{heading_.cos}, Real{heading_.sin}};
    const Real accel = (Real{u.right} + Real{u.left}) / constants_.accel_per_torque_sum;
    const Real angular = constants_.alpha_numerator * (Real{u.right} - Real{u.left}) / constants_.alpha_denominator;
    plant_substep<1>(constants_, lane, accel, angular, h, Real{d[0]}, Real{d[1]}, Real{d[2]});
    state_ = {lane.x[0], lane.y[0], lane.theta[0], lane.v[0], lane.omega[0]};
    heading_ = {lane.cos[0], lane.sin[0]};
    return;
  }
  const double T = config_.plant.actuator.time_constant;
  const Torques start = lag_;
  const Torques mid = lagged(start, u, std::exp(-h / (2 * T)));
  const Torques end = lagged(start, u, std::exp(-h / T));
  staged_substep(robot_, state_, start, mid, end, h, d[0], d[1], d[2]);
  heading_ = Heading::of(state_.theta);
  lag_ = end;
}

bool RealPlant::advance(int k) {
  for (int j = 0; j < steps_per_sample_; ++j) {
    const Torques u = command_at(step_);
    if (mujoco_) {
      // MuJoCo holds the applied torque over its step: q at the step's start (PLANT.md).
      try {
        mujoco_->step(lagged_ ? lag_ : u);
      } catch (const std::runtime_error&) {
        return false;  // MuJoCo found the state non-finite: the run diverged
      }
      if (lagged_) lag_ = lagged(lag_, u, std::exp(-step_length_ / config_.plant.actuator.time_constant));
      state_ = mujoco_->state();
      heading_ = Heading::of(state_.theta);
    } else {
      step_model(u, k, j);
    }
    ++step_;
    remember();
    if (!is_finite(state_)) return false;
  }
  return true;
}

}  // namespace cdnc::detail
