// A configuration written back as JSON (GET /api/config, a run's detail, `cdnc config`): every
// field with the value in use, the plant section whole (PLANT.md, "Outputs").
#include "cdnc/io/json.hpp"

namespace cdnc::io {

namespace {

//! The whole plant section with the values in use (PLANT.md, "Outputs"): an omitted
//! plant.substeps shows substeps; a plant.robot value left null stays null.
json plant_to_json(const Config& c) {
  const PlantParams& p = c.plant;
  const auto optional = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  return {{"engine", to_string(p.engine)},
          {"robot",
           {{"mass", optional(p.mass)},
            {"inertia", optional(p.inertia)},
            {"wheel_radius", optional(p.wheel_radius)},
            {"track_width", optional(p.track_width)}}},
          {"substeps", plant_substeps(c)},
          {"sensing",
           {{"latency", p.sensing.latency},
            {"position_noise", p.sensing.position_noise},
            {"heading_noise", p.sensing.heading_noise},
            {"velocity_noise", p.sensing.velocity_noise},
            {"seed", p.sensing.seed}}},
          {"actuator", {{"latency", p.actuator.latency}, {"time_constant", p.actuator.time_constant}}},
          {"mujoco",
           {{"timestep", p.mujoco.timestep},
            {"integrator", to_string(p.mujoco.integrator)},
            {"friction", p.mujoco.friction},
            {"wheel_mass", p.mujoco.wheel_mass}}}};
}

}  // namespace

json config_to_json(const Config& c) {
  return {
      {"robot",
       {{"wheel_radius", c.robot.wheel_radius},
        {"track_width", c.robot.track_width},
        {"mass", c.robot.mass},
        {"inertia", c.robot.inertia},
        {"max_wheel_speed", c.robot.max_wheel_speed}}},
      {"trajectory", trajectory_to_json(c.trajectory)},
      {"sample_time", c.sample_time},
      {"substeps", c.substeps},
      {"initial_pose", {{"x", c.initial_pose.x}, {"y", c.initial_pose.y}, {"theta", c.initial_pose.theta}}},
      {"disturbance", {{"amplitude", c.disturbance.amplitude}, {"frequency", c.disturbance.frequency}}},
      {"controller",
       {{"kind", to_string(c.controller.kind)},
        {"torque_limit", c.controller.torque_limit},
        {"mpc",
         {{"discount", c.controller.mpc.discount},
          {"max_iterations", c.controller.mpc.max_iterations},
          {"tolerance", c.controller.mpc.tolerance}}}}},
      {"pso",
       {{"particles", c.pso.particles},
        {"iterations", c.pso.iterations},
        {"inertia", c.pso.inertia},
        {"c1", c.pso.c1},
        {"c2", c.pso.c2},
        {"velocity_clamp", c.pso.velocity_clamp},
        {"lower", weights_to_json(c.pso.lower)},
        {"upper", weights_to_json(c.pso.upper)},
        {"seed", c.pso.seed}}},
      {"tuning",
       {{"mode", to_string(c.tuning.mode)},
        {"horizon", c.tuning.horizon},
        {"warmup_iterations", c.tuning.warmup_iterations},
        {"rescatter", c.tuning.rescatter},
        {"terminal_weight", c.tuning.terminal_weight},
        {"discount", c.tuning.discount},
        {"first_weight", c.tuning.first_weight},
        {"horizon_cost_weights", c.tuning.horizon_cost_weights},
        {"cost_weights", c.tuning.cost_weights},
        {"optimizer", to_string(c.tuning.optimizer)},
        {"evaluations", c.tuning.evaluations},
        {"cmaes",
         {{"population", c.tuning.cmaes.population},
          {"sigma0", c.tuning.cmaes.sigma0},
          {"cc", c.tuning.cmaes.cc},
          {"cs", c.tuning.cmaes.cs},
          {"c1", c.tuning.cmaes.c1},
          {"cmu", c.tuning.cmaes.cmu},
          {"force_bounds", c.tuning.cmaes.force_bounds}}},
        {"xnes",
         {{"population", c.tuning.xnes.population},
          {"sigma0", c.tuning.xnes.sigma0},
          {"eta_mu", c.tuning.xnes.eta_mu},
          {"eta_sigma", c.tuning.xnes.eta_sigma},
          {"eta_b", c.tuning.xnes.eta_b},
          {"force_bounds", c.tuning.xnes.force_bounds}}},
        {"sade",
         {{"population", c.tuning.sade.population},
          {"variant", c.tuning.sade.variant},
          {"variant_adptv", c.tuning.sade.variant_adptv}}}}},
      {"scorecard", {{"settle_time", c.scorecard.settle_time}}},
      {"plant", plant_to_json(c)},
  };
}

}  // namespace cdnc::io
