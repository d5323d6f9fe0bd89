#pragma once
// Robustness studies: Monte Carlo over the robot, the start and the disturbance. A study is a
// base configuration with its controller parameters, a number of trials and a list of
// variations; trial i draws its values from a generator seeded by (seed, i) alone, so a trial
// is the same whichever shard, thread or machine runs it.

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/controllers/scorecard.hpp"
#include "cdnc/plant/simulation.hpp"

namespace cdnc {

class TaskPool;

//! The fields a study may vary. robot.mass and robot.inertia change the real plant only (they
//! are plant.robot.mass and .inertia): the controller's dynamic inversion and the on-line
//! tuner's prediction model keep the base values. Every numeric field of PLANT.md's `plant`
//! section may be varied; the latencies and MuJoCo's timestep live on a grid and are varied
//! by `choice` only.
enum class StudyField {
  robot_mass,
  robot_inertia,
  initial_pose_x,
  initial_pose_y,
  initial_pose_theta,
  disturbance_amplitude,
  disturbance_frequency,
  controller_torque_limit,
  plant_robot_mass,
  plant_robot_inertia,
  plant_robot_wheel_radius,
  plant_robot_track_width,
  plant_sensing_latency,
  plant_sensing_position_noise,
  plant_sensing_heading_noise,
  plant_sensing_velocity_noise,
  plant_actuator_latency,
  plant_actuator_time_constant,
  plant_mujoco_timestep,
  plant_mujoco_friction,
  plant_mujoco_wheel_mass,
};

inline constexpr std::array<StudyField, 21> kStudyFields = {
    StudyField::robot_mass,           StudyField::robot_inertia,
    StudyField::initial_pose_x,       StudyField::initial_pose_y,
    StudyField::initial_pose_theta,   StudyField::disturbance_amplitude,
    StudyField::disturbance_frequency, StudyField::controller_torque_limit,
    StudyField::plant_robot_mass,     StudyField::plant_robot_inertia,
    StudyField::plant_robot_wheel_radius, StudyField::plant_robot_track_width,
    StudyField::plant_sensing_latency, StudyField::plant_sensing_position_noise,
    StudyField::plant_sensing_heading_noise, StudyField::plant_sensing_velocity_noise,
    StudyField::plant_actuator_latency, StudyField::plant_actuator_time_constant,
    StudyField::plant_mujoco_timestep, StudyField::plant_mujoco_friction,
    StudyField::plant_mujoco_wheel_mass};

//! The dotted name (`robot.mass`).
const char* to_string(StudyField field);
//! The field by its dotted name; empty if it is not one of kStudyFields.
std::optional<StudyField> study_field_from_string(std::string_view name);

//! The scorecard's figures by name, in the order of the `metrics` JSON object.
inline constexpr std::array<std::string_view, 8> kMetricNames = {
    "mse", "rms_position", "max_position", "rms_heading",
    "iae_position", "effort", "saturated", "wheel_limited"};
//! Figure `index` of kMetricNames; empty for an unsettled figure or a non-finite value.
std::optional<double> metric_value(const Metrics& metrics, int index);
//! The index in kMetricNames; -1 if unknown.
int metric_index(std::string_view name);

enum class Distribution {
  uniform, ///< [low, high]: low + (high − low) · u
  normal,  ///< [mean, sd]: Box–Muller; a value outside the field's range is drawn again
  choice,  ///< [values…]: one of them, each equally likely
};

struct Variation {
  StudyField field = StudyField::robot_mass;
  Distribution distribution = Distribution::uniform;
  std::vector<double> parameters; ///< uniform [low, high], normal [mean, sd], choice [values…]
};

//! A trial fails when a metric exceeds its limit (or the run diverged).
struct FailureLimit {
  int metric = 0;     ///< index in kMetricNames
  double limit = 0;   ///< fails when metric > limit
};

inline constexpr int kMaxStudyTrials = 100000;
//! RK4 substeps of one whole study (trials × the work of one trial), like kMaxTuningSubsteps.
inline constexpr double kMaxStudySubsteps = 1e12;

struct Study {
  Config base;                          ///< validated on its own (its fields named `base.…`)
  Weights weights;                      ///< the controller's parameters (the kind's length)
  int trials = 100;                     ///< 1 … kMaxStudyTrials
  std::uint64_t seed = 1;               ///< of the draws (tuned trials keep base.pso.seed)
  std::vector<Variation> variations;    ///< each field at most once
  std::vector<FailureLimit> failure;    ///< each metric at most once
  bool tune = false;                    ///< false: fixed weights; true: each trial tunes afresh
};

//! Throws ConfigError for the first bad field: `trials`, `variations[2].field`,
//! `variations[0].normal`, `failure.mse`, `weights`, or the base's own (`base.pso.particles`).
void validate(const Study& study);

//! RK4 substeps of one trial (a simulation, or a tuning job when tune is true).
double trial_work(const Study& study);

//! Trial i's values, one per variation in the study's order. Depends only on (seed, i).
std::vector<double> draw_trial(const Study& study, int index);

//! The base with the values applied: the controller's configuration and the real plant's robot.
struct TrialSetup {
  Config config;     ///< the base with pose, disturbance, torque limit of the trial
  RobotParams plant; ///< the base robot with the trial's mass and inertia
};
TrialSetup apply_values(const Study& study, const std::vector<double>& values);

struct PathPoint {
  double x = 0, y = 0;
};

struct TrialResult {
  int trial = 0;
  std::vector<double> values;      ///< one per variation
  Outcome outcome = Outcome::completed;
  bool failed = false;             ///< diverged, or a metric above its failure limit
  Metrics metrics;
  std::vector<PathPoint> path;     ///< decimated x–y path, only if asked for (StudyOptions)
};

struct StudyOptions {
  int threads = 0;                 ///< trials in parallel; 0 = one per hardware core (no pool)
  TaskPool* pool = nullptr;        ///< shared threads (the server's tuning pool, leased while the
                                   ///< study runs); null = a pool of `threads` for this study
  int shard = 0;                   ///< run the trials i with i mod shards == shard
  int shards = 1;
  const std::atomic<bool>* cancel = nullptr; ///< checked between trials
  int path_trials = 0;             ///< keep paths of the trials with index < path_trials
  int path_points = 100;           ///< at most this many points per kept path
};

//! One trial, on the calling thread (a tuned trial tunes with one thread).
TrialResult run_trial(const Study& study, int index, const StudyOptions& options = {});

//! Runs the study's trials of the shard, in parallel, and reports each to `on_trial` on the
//! calling thread in increasing trial order, whatever the thread count. Returns false if
//! cancelled (the trials reported so far are a prefix of the shard's).
bool run_study(const Study& study, const StudyOptions& options,
               const std::function<void(const TrialResult&)>& on_trial);

// ---- Summary -------------------------------------------------------------------------------

//! What a summary needs of a trial: its varied values, failed, and its metrics (kMetricNames
//! order; empty = null).
struct TrialRecord {
  int trial = 0;
  std::vector<double> values;
  bool failed = false;
  std::array<std::optional<double>, kMetricNames.size()> metrics;
};

struct MetricSummary {
  int count = 0; ///< trials where the metric is not null
  double mean = 0, sd = 0, min = 0, p5 = 0, p50 = 0, p95 = 0, max = 0;
};

struct StudySummary {
  int trials = 0;
  int failed = 0;
  std::vector<std::string> fields;                                      ///< varied fields
  std::array<MetricSummary, kMetricNames.size()> metrics;               ///< count 0: all null
  //! spearman[f][m]: rank correlation of field f with metric m over the trials where the
  //! metric is not null; empty when fewer than 2 trials or either side is constant.
  std::vector<std::array<std::optional<double>, kMetricNames.size()>> spearman;
};

//! Percentile p ∈ [0, 1] of sorted values: linear interpolation between closest ranks,
//! x[h] with h = (n − 1) p (NumPy's default, Hyndman–Fan type 7).
double percentile(const std::vector<double>& sorted, double p);
//! Ranks 1 … n, tied values sharing the average of their ranks.
std::vector<double> average_ranks(const std::vector<double>& values);
//! Pearson correlation of the average ranks; empty when n < 2 or either side is constant.
std::optional<double> spearman(const std::vector<double>& a, const std::vector<double>& b);

//! The summary of `records` (any order); `fields` names the values of each record.
StudySummary summarize(const std::vector<std::string>& fields, const std::vector<TrialRecord>& records);

}  // namespace cdnc
