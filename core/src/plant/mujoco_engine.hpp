#pragma once
// Engine mujoco (docs/spec/PLANT.md): the real robot integrated by MuJoCo 2.2.2 from the MJCF
// template core/models/differential_drive.xml, embedded in the library at build time.

#include <memory>
#include <string>

#include "cdnc/config.hpp"
#include "cdnc/plant/robot.hpp"

namespace cdnc {

//! The real robot integrated by MuJoCo 2.2.2 (PLANT.md, "Engine mujoco"): a model written from the
//! real robot's values, loaded once, stepped one MuJoCo step at a time.
class MujocoEngine {
 public:
  //! `robot` holds the REAL robot's values (mass, inertia, wheel_radius, track_width, max_wheel_speed);
  //! the robot starts at rest at `pose`. Throws std::invalid_argument when the wheels leave the
  //! chassis no mass or yaw inertia (2·wheel_mass ≥ mass, or the wheels' yaw inertia ≥ inertia)
  //! or timestep ≤ 0 or friction < 0 (each naming its field), std::runtime_error with MuJoCo's
  //! message when MuJoCo refuses the model.
  MujocoEngine(const RobotParams& robot, const MujocoParams& settings, const Pose& pose);
  ~MujocoEngine();
  MujocoEngine(MujocoEngine&&) noexcept;
  MujocoEngine& operator=(MujocoEngine&&) noexcept;
  MujocoEngine(const MujocoEngine&) = delete;
  MujocoEngine& operator=(const MujocoEngine&) = delete;

  //! One step of settings.timestep with these motor torques held over it [N·m] (the motor at or
  //! beyond max_wheel_speed in the torque's direction delivers none: PLANT.md). Throws
  //! std::runtime_error if MuJoCo finds a non-finite or huge (> 1e10) position, velocity,
  //! acceleration or torque (it would otherwise zero the torque or reset the robot to its start).
  void step(Torques applied);

  //! The chassis's state: x, y, yaw θ unwrapped continuously across steps, v = forward speed in
  //! the chassis frame, ω = yaw rate.
  RobotState state() const;

  double time() const;  ///< [s] since the start: steps × timestep

  //! The wheels' speeds relative to the chassis [rad/s] (the motors' shafts).
  WheelSpeeds wheel_speeds() const;

  //! The MJCF text loaded for these values (the template filled in), for a reader or MuJoCo's
  //! own viewer.
  static std::string model_xml(const RobotParams& robot, const MujocoParams& settings, const Pose& pose);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cdnc
