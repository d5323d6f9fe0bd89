#pragma once
// The robot that is driven (docs/spec/PLANT.md), behind one small interface the sample loop
// calls: measure what the controller sees, hand it the command, advance one sample. Inside:
// the sensor (latency on the plant's step grid, Gaussian noise), the motors (a delay line and
// an exact first-order lag) and the engine (MODEL.md's RK4 with the real robot's values, or
// MuJoCo). The controllers, the tuner's prediction and the MPC never see this class: they read
// Config::robot and the measurement only.
//
// With every plant field at its default it is MODEL.md's plant bit for bit: the state is
// measured as it is and advanced by the kernels' own substeps (plant_lanes.hpp).

#include <memory>
#include <optional>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/plant/robot.hpp"
#include "cdnc/plant/simulation.hpp"
#include "cdnc/random.hpp"
#include "kernels/plant_lanes.hpp"

namespace cdnc {
class MujocoEngine;  // plant/mujoco_engine.hpp
}

namespace cdnc::detail {

//! What the controller sees at t_k: m(k), with cos and sin of its heading.
struct Measurement {
  RobotState state;
  Heading heading;
};

//! `reference` itself when the real wheels are the nominal ones; else a copy in `own` whose
//! wheel speeds ω_rr, ω_rl are those of the real robot's wheel radius and track width.
const Reference& scoring_reference(const Reference& reference, const RobotParams& nominal,
                                   const RobotParams& real, std::optional<Reference>& own);

//! PLANT.md's warnings for a run of this configuration (engine mujoco applies no disturbance).
void append_plant_warnings(const Config& config, std::vector<Warning>& warnings);

//! A study's trial may replace the real robot (its mass and inertia): `robot` then stands in
//! for real_robot(config).
class RealPlant {
 public:
  RealPlant(const Config& config, const RobotParams& robot, const RunGrid& grid);
  ~RealPlant();
  RealPlant(const RealPlant&) = delete;
  RealPlant& operator=(const RealPlant&) = delete;

  const RobotParams& robot() const { return robot_; }
  //! s(t_k), the real state, and cos/sin of its heading.
  const RobotState& state() const { return state_; }
  const Heading& heading() const { return heading_; }

  //! Step 1 of PLANT.md at sample k: m(k) = s(max(t_0, t_k − latency)) + n(k). Call once a
  //! sample, in order: it draws the sample's noise.
  Measurement measure(int k);
  //! Step 3: τ(k), the clamped command computed at t_k, enters the delay line.
  void command(Torques torques);
  //! The torque the motors apply at t_k (after command(k)): q(t_k) with a lag, else u(t_k).
  Torques applied() const;
  //! Steps 4 and 5: s(t_k) → s(t_{k+1}). False when the state stopped being finite.
  bool advance(int k);

  //! Whether results carry the measured columns (a sensing σ or latency is non-zero) and the
  //! applied-torque columns (an actuator latency or lag is non-zero).
  bool reports_measurement() const { return measured_; }
  bool reports_applied() const { return delayed_ || lagged_; }
  //! The plant's steps integrated so far (RK4 substeps, or MuJoCo steps).
  long long steps() const { return step_; }

 private:
  Torques command_at(long long step) const;  // u over the plant step that starts at `step`
  void step_model(Torques u, int k, int j);  // one RK4 substep of engine model
  void remember();                           // s at the current step boundary, for the latency

  const Config& config_;
  RobotParams robot_;
  PlantConstants constants_;
  int steps_per_sample_;  ///< plant steps a sample: plant.substeps, or Ts / mujoco.timestep
  double step_length_;    ///< h_p [s]
  long long step_ = 0;    ///< plant steps taken since t_0
  RobotState state_;
  Heading heading_;
  std::vector<double> own_disturbance_;  ///< the disturbance on the plant's grid, if not the run's
  const double* disturbance_ = nullptr;  ///< disturbance_table's layout on the plant's grid

  bool measured_ = false;
  long long sensing_delay_ = 0;        ///< plant steps
  std::vector<Measurement> history_;   ///< the last sensing_delay_ + 1 step boundaries, a ring
  Random noise_;

  bool delayed_ = false, lagged_ = false;
  long long actuator_delay_ = 0;       ///< plant steps
  std::vector<Torques> commands_;      ///< τ(0) … τ(k), with an actuator latency
  Torques last_command_{};             ///< τ(k)
  Torques lag_{};                      ///< q at the current step boundary

  std::unique_ptr<MujocoEngine> mujoco_;
};

}  // namespace cdnc::detail
