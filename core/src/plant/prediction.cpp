#include "cdnc/plant/prediction.hpp"

#include <cmath>

#include "kernels/prediction_lanes.hpp"

namespace cdnc {

PredictionModel::PredictionModel(const RobotParams& robot, double sample_time, int substeps_per_sample)
    : substeps(substeps_per_sample),
      h(sample_time / substeps_per_sample),
      accel_per_torque(1 / (robot.mass * robot.wheel_radius)),
      alpha_per_torque(robot.track_width / (2 * robot.wheel_radius * robot.inertia)),
      inv_radius(1 / robot.wheel_radius),
      half_track(robot.track_width / 2),
      max_wheel_speed(robot.max_wheel_speed),
      half_radius(robot.wheel_radius / 2),
      radius_over_track(robot.wheel_radius / robot.track_width) {}

// The batch kernels' model with one lane, so that one robot and a lane of a batch integrate
// bit for bit alike. With d = 0 and torques held, v and ω ramp linearly, so RK4's stage
// headings are θ plus known small angles (δ2 = hω/2, δ3 = hω₂/2, δ4 = 2·δ3, ω₂ = ω + hα/2) and
// θ advances by exactly δ4: rotating cos/sin by them replaces four sin/cos calls a substep
// (and δ2 = δ3 − (h/2)²α, a rotation fixed for the sample).
void PredictionModel::advance(RobotState& s, Heading& heading, Torques tau) const {
  using Real = lanes::Real<1>;
  detail::LaneState<1> lane{Real{s.x}, Real{s.y}, Real{s.theta}, Real{s.v}, Real{s.omega},
                            Real{heading.cos}, Real{heading.sin}};
  detail::advance<1>(*this, lane, Real{tau.right}, Real{tau.left});
  s = {lane.x[0], lane.y[0], lane.theta[0], lane.v[0], lane.omega[0]};
  heading = {lane.cos[0], lane.sin[0]};
}

}  // namespace cdnc
