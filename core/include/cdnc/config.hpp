#pragma once
// Every parameter of a run, with the defaults and units of docs/spec/MODEL.md ("paper" preset).
// Plain structs: fill them in, call validate() once at the boundary, then hand them to the core.

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cdnc/controllers/controller_kind.hpp"
#include "cdnc/reference/waypoints.hpp"
#include "cdnc/controllers/weights.hpp"

namespace cdnc {

//! Number of CDNC weights: v11 v12 v13 v24 v25 v26 v37 v38 v39 w11 w12 w13 w21 w22 w23 M1 M2.
//! Other kinds have their own count (parameter_count); Weights holds any of them.
inline constexpr int kWeightCount = 17;

//! Number of terms of the per-sample cost c(k) (eq. 21): e_x², e_y², e_θ², right and left wheel.
inline constexpr int kCostTerms = 5;

struct RobotParams {
  double wheel_radius = 0.075;    ///< r [m]
  double track_width = 0.39;      ///< L, wheel separation [m]
  double mass = 10.0;             ///< m [kg]
  double inertia = 0.34;          ///< I, yaw inertia [kg·m²]
  double max_wheel_speed = 13.33; ///< clamp on each wheel's speed [rad/s]
};

enum class TrajectoryKind { paper, circle, figure_eight, waypoints };

struct TrajectoryParams {
  TrajectoryKind kind = TrajectoryKind::paper;
  //! Run length [s]; N = round(duration / sample_time) samples. A waypoint path read from a
  //! document without one gets its last knot (waypoint_duration).
  double duration = 120.0;
  double radius = 1.0;     ///< circle radius R [m]
  double amplitude = 1.0;  ///< figure-eight amplitude A [m]
  double period = 60.0;    ///< circle and figure-eight period P [s]
  WaypointPath waypoints;  ///< kind waypoints: the user's path (docs/spec/PATHS.md)
  //! The kind-specific fields a document named ("radius", "points", …), so that validate()
  //! refuses those of another kind; C++ callers that set fields directly leave it empty.
  std::vector<std::string> named;
};

//! Whether `name` (without "trajectory.") is a field of kind waypoints alone.
bool is_waypoint_field(const std::string& name);

struct Pose {
  double x = 0.2;     ///< [m]
  double y = 0.0;     ///< [m]
  double theta = 0.0; ///< [rad]
};

//! d(t) = amplitude · sin(frequency · t), added to v and ω of the real plant only.
struct Disturbance {
  double amplitude = 0.01; ///< [m/s and rad/s]
  double frequency = 2.0;  ///< [rad/s]
};

//! The MPC solver's settings (BASELINES.md, `mpc`), used by controller.kind mpc only; its
//! weights are the run's `weights` (cdnc/mpc.hpp, MpcParams, holds both for the solver).
struct MpcSettings {
  double discount = 1;     ///< γ: predicted sample j counts γ^(j−1), (0, 1] [1]
  int max_iterations = 50; ///< solver iterations per sample, 1 … 1000
  double tolerance = 1e-8; ///< stop when an iteration lowers J by less than tolerance·max(1, J), [0, 1)
};

struct ControllerParams {
  ControllerKind kind = ControllerKind::cdnc; ///< the law (BASELINES.md); fixes the weights' length
  double torque_limit = 3.0; ///< actuator saturation, |τ| ≤ limit [N·m]
  MpcSettings mpc;           ///< kind mpc's solver
};

struct PsoParams {
  int particles = 20;
  int iterations = 25;         ///< per episode (offline) or per sample (online)
  double inertia = 0.7298;     ///< w, eq. 22
  double c1 = 1.49618;         ///< cognitive acceleration, eq. 22
  double c2 = 1.49618;         ///< social acceleration, eq. 22
  double velocity_clamp = 0.2; ///< |V_d| ≤ velocity_clamp · (upper_d − lower_d)
  Weights lower = controller_info(ControllerKind::cdnc).lower; ///< the kind's length and box
  Weights upper = controller_info(ControllerKind::cdnc).upper; ///< (use_kind sets both)
  std::uint64_t seed = 1;
};

enum class TuningMode { offline, online };

//! The optimiser that tunes the parameters (docs/tuning.md, "Optimisers"): the paper's PSO, or
//! one of pagmo2's. Every one spends the same budget (tuning_budget) and evaluates through the
//! same batch kernels.
enum class OptimizerKind { pso, cmaes, xnes, sade };

//! pagmo::cmaes's settings (tuning.cmaes); −1 lets pagmo derive a rate from the population and
//! dimension, as in pagmo. The run's seed is pso.seed.
struct CmaesSettings {
  int population = 20;       ///< λ, candidates a generation, 5 … 1000 (pagmo needs at least 5)
  double sigma0 = 0.3;       ///< initial step size, a fraction of each dimension's box width, (0, 1]
  double cc = -1;            ///< time horizon of the evolution path, [0, 1] or −1 (automatic)
  double cs = -1;            ///< time horizon of the step-size path, [0, 1] or −1
  double c1 = -1;            ///< rank-one learning rate, [0, 1] or −1
  double cmu = -1;           ///< rank-μ learning rate, [0, 1] or −1
  bool force_bounds = true;  ///< clip candidates to the box (pagmo's force_bounds)
};

//! pagmo::xnes's settings (tuning.xnes); −1 lets pagmo derive a rate. pagmo's own values (σ0 0.5,
//! η_μ 1, η_σ = η_B ≈ 0.05 for 17 weights) lose the robot on line at most seeds; the defaults
//! below, slower rates from a narrower start, were chosen on seeds 101–110 and checked on
//! 201–215 (docs/tuning.md, "xNES's defaults").
struct XnesSettings {
  int population = 20;       ///< candidates a generation, 4 … 1000
  double sigma0 = 0.1;       ///< initial step size, a fraction of the box width, (0, 1] or −1 (pagmo's automatic, 0.5)
  double eta_mu = 0.5;       ///< learning rate of the mean, (0, 1] or −1 (pagmo: 1)
  double eta_sigma = 0.005;  ///< learning rate of the step size, (0, 1] or −1 (pagmo's automatic)
  double eta_b = 0.001;      ///< learning rate of the covariance shape, (0, 1] or −1 (pagmo's automatic)
  bool force_bounds = true;  ///< clip candidates to the box
};

//! pagmo::sade's settings (tuning.sade): self-adaptive differential evolution.
struct SadeSettings {
  int population = 20;   ///< individuals, 7 … 1000 (pagmo needs at least 7)
  int variant = 2;       ///< pagmo's mutation variant 1 … 18 (2: DE/rand/1/exp)
  int variant_adptv = 1; ///< 1: jDE, 2: iDE (pagmo's adaptation of F and CR)
};


struct TuningParams {
  TuningMode mode = TuningMode::online;
  int horizon = 20; ///< samples predicted per fitness evaluation (online)
  std::array<double, kCostTerms> cost_weights = {1, 1, 1, 1, 1}; ///< shape the fitness only
  // Extensions to MODEL.md's online tuning (README, "Tuning"). MODEL.md's plain algorithm:
  // warmup_iterations = pso.iterations, rescatter = false, terminal_weight = 0, discount = 1,
  // first_weight = 1, horizon_cost_weights all 1 (and, for the CDNC, MODEL.md's ±3 box for all
  // 15 network weights in pso.lower/upper).
  int warmup_iterations = 375; ///< online: PSO iterations at sample 0, robot and swarm both new
  bool rescatter = true;       ///< online: every pso.iterations moves, every particle but the
                               ///< global best's restarts at a random position at rest (personal
                               ///< bests are kept): once a sample, and each warm-up round
  //! online: a terminal cost, terminal_weight · (e_x² + e_y²) at the horizon's last sample k+H,
  //! added to the fitness's sum before dividing by H [1/m²·(unit of c)]; 0 is MODEL.md's fitness.
  double terminal_weight = 500.0;
  //! online: the j-th predicted sample (j = 1 … H) counts γ^(j−1) in the fitness, a weighted
  //! mean Σ γ^(j−1) c(k+j) / Σ γ^(j−1) (the terminal cost counts γ^(H−1) too; the first sample
  //! first_weight instead of γ⁰, in both sums); 1 is MODEL.md's mean.
  double discount = 0.9;
  //! online: the first predicted sample counts first_weight instead of 1 (the later ones keep
  //! γ^(j−1)) [1]. Only the first sample's torques are ever applied, and the wheel speeds at k+1
  //! they give are predicted exactly (the disturbance acts on the pose only); 1 is MODEL.md's.
  double first_weight = 20.0;
  //! online: the horizon fitness weighs the terms e_x², e_y², e_θ², right and left wheel of each
  //! predicted c(k+j) by these, times cost_weights [1]; all 1 is MODEL.md's. The default keeps
  //! the robot on the path while the first weight and the discount chase the wheel speeds.
  std::array<double, kCostTerms> horizon_cost_weights = {50, 50, 5, 1, 1};
  //! Which optimiser tunes (pso: the paper's swarm, bit for bit; docs/tuning.md).
  OptimizerKind optimizer = OptimizerKind::pso;
  //! The search budget: fitness evaluations of new candidates a run (offline) or a sample
  //! (online); 0 = pso.particles × pso.iterations. Scoring the initial population (or, online,
  //! re-scoring the remembered one and the incumbent) comes on top, the same way for every
  //! optimiser; the sample-0 warm-up gets pso.particles × warmup_iterations. TuningResult
  //! reports what was spent.
  int evaluations = 0;
  CmaesSettings cmaes; ///< optimizer cmaes
  XnesSettings xnes;   ///< optimizer xnes
  SadeSettings sade;   ///< optimizer sade
};

//! The real plant's sensors (PLANT.md, `plant.sensing`): what the controller sees at t_k.
struct SensingParams {
  double latency = 0;        ///< the controller at t_k sees the state of t_k − latency [s], a multiple of the plant's step
  double position_noise = 0; ///< σ of the noise added to x and y [m]
  double heading_noise = 0;  ///< σ of the noise added to θ [rad]
  double velocity_noise = 0; ///< σ of the noise added to v and ω [m/s and rad/s]
  std::uint64_t seed = 1;    ///< seed of the noise, 0 … 2⁵³
};

//! The real plant's motors (PLANT.md, `plant.actuator`): when and how a command is applied.
struct ActuatorParams {
  double latency = 0;       ///< the torque computed at t_k reaches the motors at t_k + latency [s]
  double time_constant = 0; ///< first-order lag T of the applied torque [s]; 0 = none
};

enum class PlantEngine { model, mujoco };
enum class MujocoIntegrator { euler, rk4 };

//! Engine mujoco's settings (PLANT.md, `plant.mujoco`).
struct MujocoParams {
  double timestep = 0.001;                                ///< MuJoCo's step, Ts/n [s]
  MujocoIntegrator integrator = MujocoIntegrator::euler;  ///< its semi-implicit Euler, or its RK4
  double friction = 1.0;                                  ///< tyre–floor sliding friction μ [1]
  double wheel_mass = 0.05;                               ///< each wheel's mass, part of the robot's [kg]
};

//! The robot that is driven (PLANT.md): the controllers, the tuner's prediction and the MPC
//! keep Config::robot and never read this. Every field at its default is MODEL.md's plant.
struct PlantParams {
  PlantEngine engine = PlantEngine::model;
  //! The real robot's values; an unset one is the nominal robot's (Config::robot).
  std::optional<double> mass, inertia, wheel_radius, track_width;
  std::optional<int> substeps; ///< engine model's RK4 substeps a sample; unset = Config::substeps
  SensingParams sensing;
  ActuatorParams actuator;
  MujocoParams mujoco;
};

//! The figures that judge a run (BASELINES.md, "Scorecard").
struct ScorecardParams {
  double settle_time = 10.0; ///< samples with t_k ≥ settle_time count as settled [s]
};

struct Config {
  RobotParams robot;
  TrajectoryParams trajectory;
  double sample_time = 0.4; ///< Ts [s]
  int substeps = 10;        ///< RK4 substeps per sample
  Pose initial_pose;
  Disturbance disturbance;
  ControllerParams controller;
  PsoParams pso;
  TuningParams tuning;
  ScorecardParams scorecard;
  PlantParams plant; ///< the real robot (PLANT.md)
};

//! Sets controller.kind and the PSO box to that kind's default box.
void use_kind(Config& config, ControllerKind kind);

//! Sets trajectory.kind; for waypoints also example_waypoint_path() and its duration (a waypoint
//! path has no default points): the defaults GET /api/config?trajectory= and cdnc config show.
void use_trajectory_kind(Config& config, TrajectoryKind kind);

//! The default configuration for a kind (its box filled in; for mpc, tuning.mode offline).
Config default_config(ControllerKind kind);

//! One invalid field: its dotted JSON path (`pso.particles`, empty for the whole document) and a
//! message naming value and rule.
struct FieldError {
  std::string field;
  std::string message;
};

//! Bad input: every invalid field found at once (`errors()`, never empty); `field()` and
//! `what()` are the first of them, for callers that report one.
class ConfigError : public std::invalid_argument {
 public:
  ConfigError(std::string field, const std::string& message)
      : std::invalid_argument(message), errors_{{std::move(field), message}} {}
  //! `errors` must not be empty.
  explicit ConfigError(std::vector<FieldError> errors)
      : std::invalid_argument(errors.front().message), errors_(std::move(errors)) {}
  const std::string& field() const { return errors_.front().field; }
  const std::vector<FieldError>& errors() const { return errors_; }

 private:
  std::vector<FieldError> errors_;
};

//! Limits that keep one request from occupying the machine for hours.
inline constexpr int kMaxSamples = 100000;
inline constexpr double kMaxSimulationSubsteps = 2e7;  ///< samples × substeps of one run
inline constexpr double kMaxTuningSubsteps = 2e9;      ///< RK4 substeps of one tuning job
//! The MPC's work in one simulation (mpc_work), in RK4 substeps, its worst case (every solve
//! runs max_iterations): the cap of a tuning job.
inline constexpr double kMaxMpcWork = 2e9;

//! Number of samples N = round(duration / sample_time).
int sample_count(const Config& config);

//! RK4 substeps a tuning job of this configuration integrates (its cost, for the work cap).
double tuning_work(const Config& config);
//! The work of kind mpc's solver over one simulation, in RK4 substeps: the horizon's
//! predictions and the dense O(H³) Gauss-Newton step of every iteration; 0 for other kinds.
double mpc_work(const Config& config);

//! Throws ConfigError(field) unless `count` is the kind's parameter count; the message reads
//! "weights must have 5 values for controller.kind kanayama, got 17".
void require_parameter_count(const std::string& field, ControllerKind kind, int count);

//! Every field out of its range, in declaration order (empty when the configuration is valid).
//! A box bound's message names the parameter (`v11`, `k_x`) as well as its path.
std::vector<FieldError> validation_errors(const Config& config);
//! Throws one ConfigError carrying every validation_errors() entry, if there is any.
void validate(const Config& config);
//! Throws ConfigError (`controller.mpc.discount`, `.max_iterations`, `.tolerance`) for a field
//! out of range. validate(Config) calls it; so does validate(MpcParams).
void validate(const MpcSettings& settings);

//! validate() plus what only tuning refuses: kind mpc with tuning.mode online (MPC is an online
//! optimiser itself; field `tuning.mode`), and the tuning-work cap.
void validate_for_tuning(const Config& config);

//! What one entry of a comparison needs: validate_for_tuning(), except that kind mpc with
//! tuning.mode online is accepted (the comparison runs MPC with its default weights then).
void validate_for_comparison(const Config& config);

//! The robot that is driven: config.robot with config.plant.robot's values where set.
RobotParams real_robot(const Config& config);

//! The same configuration with the plant at its defaults: the nominal robot driven as MODEL.md
//! says. What the tuner's own episodes drive (offline fitness and its best-so-far record).
Config with_model_plant(Config config);

//! RK4 substeps a sample of engine model's real plant: plant.substeps, else substeps.
int plant_substeps(const Config& config);

//! Yaw inertia of engine mujoco's two wheels about the chassis's centre [kg·m²]: thin discs of
//! `wheel_mass` and the robot's wheel radius at ±track_width/2. The chassis carries the rest
//! of `robot.inertia`.
double mujoco_wheels_yaw_inertia(const RobotParams& robot, double wheel_mass);

//! Largest seed a JSON reader can hold exactly (2⁵³).
inline constexpr std::uint64_t kMaxSeed = 9007199254740992ULL;

const char* to_string(TrajectoryKind kind);
const char* to_string(TuningMode mode);
const char* to_string(PlantEngine engine);
const char* to_string(MujocoIntegrator integrator);
const char* to_string(OptimizerKind kind);

//! Search evaluations a run (offline) or a sample (online) gets: tuning.evaluations, or
//! pso.particles × pso.iterations when that is 0.
long long tuning_budget(const Config& config);
//! Population size of the configured optimiser (pso.particles for pso).
int population_size(const Config& config);

}  // namespace cdnc
