#include "cdnc/study/study.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "cdnc/random.hpp"
#include "cdnc/tuning/tuning.hpp"
#include "cdnc/tuning/task_pool.hpp"
#include "format_number.hpp"

namespace cdnc {
namespace {

using detail::format;

//! The range validate(Config) allows a field: lo < value ≤ hi when open_low, else lo ≤ value ≤ hi.
struct FieldRange {
  double lo, hi;
  bool open_low;
  bool contains(double v) const {
    return std::isfinite(v) && (open_low ? v > lo : v >= lo) && v <= hi;
  }
  std::string describe() const {
    return open_low ? "greater than " + format(lo) + " and at most " + format(hi)
                    : "between " + format(lo) + " and " + format(hi);
  }
};

FieldRange range_of(StudyField field) {
  switch (field) {
    case StudyField::robot_mass:
    case StudyField::robot_inertia:
    case StudyField::controller_torque_limit: return {0, 1e6, true};
    case StudyField::initial_pose_x:
    case StudyField::initial_pose_y: return {-1e6, 1e6, false};
    case StudyField::initial_pose_theta: return {-1e3, 1e3, false};
    case StudyField::disturbance_amplitude: return {-100, 100, false};
    case StudyField::disturbance_frequency: return {-1e4, 1e4, false};
    case StudyField::plant_robot_mass:
    case StudyField::plant_robot_inertia: return {0, 1e6, true};
    case StudyField::plant_robot_wheel_radius: return {0, 10, true};
    case StudyField::plant_robot_track_width: return {0, 100, true};
    case StudyField::plant_sensing_latency:
    case StudyField::plant_actuator_latency:
    case StudyField::plant_actuator_time_constant: return {0, 10, false};
    case StudyField::plant_sensing_position_noise:
    case StudyField::plant_sensing_heading_noise:
    case StudyField::plant_sensing_velocity_noise: return {0, 1, false};
    case StudyField::plant_mujoco_timestep: return {1e-4, 60, false};
    case StudyField::plant_mujoco_friction: return {0.01, 5, false};
    case StudyField::plant_mujoco_wheel_mass: return {0.001, 10, false};
  }
  return {0, 0, false};
}

//! Fields whose values must sit on a grid that depends on the rest of the configuration.
bool on_a_grid(StudyField field) {
  return field == StudyField::plant_sensing_latency || field == StudyField::plant_actuator_latency ||
         field == StudyField::plant_mujoco_timestep;
}

const char* to_string(Distribution d) {
  switch (d) {
    case Distribution::uniform: return "uniform";
    case Distribution::normal: return "normal";
    case Distribution::choice: return "choice";
  }
  return "?";
}

std::uint64_t mix(std::uint64_t z) {  // splitmix64's finaliser
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

//! The seed of trial `index`'s generator: a function of (seed, index) only.
std::uint64_t trial_seed(std::uint64_t seed, int index) {
  return mix(mix(seed + 0x9e3779b97f4a7c15ULL) + static_cast<std::uint64_t>(index));
}

constexpr int kMaxRedraws = 1000;

double draw(const Variation& v, Random& random) {
  const auto& p = v.parameters;
  switch (v.distribution) {
    case Distribution::uniform: return p[0] + (p[1] - p[0]) * random.uniform();
    case Distribution::choice: {
      const auto n = p.size();
      const auto i = std::min(n - 1, static_cast<std::size_t>(random.uniform() * static_cast<double>(n)));
      return p[i];
    }
    case Distribution::normal: {
      const FieldRange range = range_of(v.field);
      for (int attempt = 0; attempt < kMaxRedraws; ++attempt) {
        const double value = p[0] + p[1] * random.standard_normal();  // two uniforms an attempt
        if (range.contains(value)) return value;
      }
      // validate() keeps at least a third of the distribution inside the range.
      throw std::logic_error(std::string("no valid draw for ") + to_string(v.field));
    }
  }
  return 0;
}

void set(TrialSetup& setup, StudyField field, double value) {
  switch (field) {
    case StudyField::robot_mass: setup.plant.mass = value; break;
    case StudyField::robot_inertia: setup.plant.inertia = value; break;
    case StudyField::initial_pose_x: setup.config.initial_pose.x = value; break;
    case StudyField::initial_pose_y: setup.config.initial_pose.y = value; break;
    case StudyField::initial_pose_theta: setup.config.initial_pose.theta = value; break;
    case StudyField::disturbance_amplitude: setup.config.disturbance.amplitude = value; break;
    case StudyField::disturbance_frequency: setup.config.disturbance.frequency = value; break;
    case StudyField::controller_torque_limit: setup.config.controller.torque_limit = value; break;
    case StudyField::plant_robot_mass: setup.plant.mass = value; setup.config.plant.mass = value; break;
    case StudyField::plant_robot_inertia: setup.plant.inertia = value; setup.config.plant.inertia = value; break;
    case StudyField::plant_robot_wheel_radius:
      setup.plant.wheel_radius = value;
      setup.config.plant.wheel_radius = value;
      break;
    case StudyField::plant_robot_track_width:
      setup.plant.track_width = value;
      setup.config.plant.track_width = value;
      break;
    case StudyField::plant_sensing_latency: setup.config.plant.sensing.latency = value; break;
    case StudyField::plant_sensing_position_noise: setup.config.plant.sensing.position_noise = value; break;
    case StudyField::plant_sensing_heading_noise: setup.config.plant.sensing.heading_noise = value; break;
    case StudyField::plant_sensing_velocity_noise: setup.config.plant.sensing.velocity_noise = value; break;
    case StudyField::plant_actuator_latency: setup.config.plant.actuator.latency = value; break;
    case StudyField::plant_actuator_time_constant: setup.config.plant.actuator.time_constant = value; break;
    case StudyField::plant_mujoco_timestep: setup.config.plant.mujoco.timestep = value; break;
    case StudyField::plant_mujoco_friction: setup.config.plant.mujoco.friction = value; break;
    case StudyField::plant_mujoco_wheel_mass: setup.config.plant.mujoco.wheel_mass = value; break;
  }
}

std::string indexed(const char* name, std::size_t i) {
  return std::string(name) + "[" + std::to_string(i) + "]";
}

void validate_variation(const Variation& v, std::size_t i) {
  const std::string where = indexed("variations", i) + "." + to_string(v.distribution);
  const FieldRange range = range_of(v.field);
  const std::string field_name = to_string(v.field);
  const auto& p = v.parameters;
  auto in_range = [&](double value, const std::string& what) {
    if (!range.contains(value)) {
      throw ConfigError(where, where + ": " + what + " " + format(value) + " is outside " + field_name +
                                   "'s range (" + range.describe() + ")");
    }
  };
  switch (v.distribution) {
    case Distribution::uniform:
      if (p.size() != 2) {
        throw ConfigError(where, where + " must be [low, high], got " + std::to_string(p.size()) + " values");
      }
      in_range(p[0], "low");
      in_range(p[1], "high");
      if (p[0] > p[1]) {
        throw ConfigError(where, where + ": low " + format(p[0]) + " must be at most high " + format(p[1]));
      }
      break;
    case Distribution::normal:
      if (p.size() != 2) {
        throw ConfigError(where, where + " must be [mean, sd], got " + std::to_string(p.size()) + " values");
      }
      in_range(p[0], "the mean");
      // With the mean inside the range and sd ≤ its width, at least P(0 ≤ Z ≤ 1) ≈ 0.34 of the
      // distribution lies inside, so redrawing ends (kMaxRedraws failures: p < 1e-180).
      if (!std::isfinite(p[1]) || p[1] < 0 || p[1] > range.hi - range.lo) {
        throw ConfigError(where, where + ": sd must be between 0 and " + format(range.hi - range.lo) +
                                     " (the width of " + field_name + "'s range), got " + format(p[1]));
      }
      break;
    case Distribution::choice:
      if (p.empty() || p.size() > 1000) {
        throw ConfigError(where, where + " must have between 1 and 1000 values, got " + std::to_string(p.size()));
      }
      for (double value : p) in_range(value, "the value");
      break;
  }
}

int thread_count(int threads, int work) {
  int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::clamp(n, 1, std::max(work, 1));
}

//! At most `points` rows, evenly spaced, the first and the last always among them.
std::vector<PathPoint> decimate(const std::vector<Sample>& samples, int points) {
  std::vector<PathPoint> path;
  const std::size_t n = samples.size();
  if (n == 0 || points <= 0) return path;
  const std::size_t wanted = std::min(n, static_cast<std::size_t>(std::max(points, 2)));
  for (std::size_t i = 0; i < wanted; ++i) {
    const std::size_t k = wanted == 1 ? 0 : i * (n - 1) / (wanted - 1);
    path.push_back({samples[k].x, samples[k].y});
  }
  return path;
}

TrialResult run_trial_on(const Study& study, const RunGrid& base_grid, int index, const StudyOptions& options) {
  TrialResult result;
  result.trial = index;
  result.values = draw_trial(study, index);
  const TrialSetup setup = apply_values(study, result.values);
  std::vector<Sample> samples;
  if (study.tune) {
    TuningOptions tuning;
    tuning.threads = 1;  // the parallelism is over trials
    tuning.cancel = options.cancel;
    tuning.plant_robot = &setup.plant;
    TuningResult run = tune(setup.config, {}, tuning);
    result.outcome = run.outcome;
    result.metrics = run.metrics;
    samples = std::move(run.samples);
  } else {
    const bool same_disturbance = setup.config.disturbance.amplitude == study.base.disturbance.amplitude &&
                                  setup.config.disturbance.frequency == study.base.disturbance.frequency;
    SimulationResult run;
    if (same_disturbance) {
      run = simulate(setup.config, base_grid, study.weights, setup.plant);
    } else {
      RunGrid grid = base_grid;
      grid.disturbance = disturbance_table(setup.config.disturbance, setup.config.sample_time,
                                           setup.config.substeps, grid.samples);
      run = simulate(setup.config, grid, study.weights, setup.plant);
    }
    result.outcome = run.outcome;
    result.metrics = run.metrics;
    samples = std::move(run.samples);
  }
  result.failed = result.outcome == Outcome::diverged;
  for (const FailureLimit& f : study.failure) {
    const auto value = metric_value(result.metrics, f.metric);
    if (value && *value > f.limit) result.failed = true;
  }
  if (index < options.path_trials) result.path = decimate(samples, options.path_points);
  return result;
}

}  // namespace

const char* to_string(StudyField field) {
  switch (field) {
    case StudyField::robot_mass: return "robot.mass";
    case StudyField::robot_inertia: return "robot.inertia";
    case StudyField::initial_pose_x: return "initial_pose.x";
    case StudyField::initial_pose_y: return "initial_pose.y";
    case StudyField::initial_pose_theta: return "initial_pose.theta";
    case StudyField::disturbance_amplitude: return "disturbance.amplitude";
    case StudyField::disturbance_frequency: return "disturbance.frequency";
    case StudyField::controller_torque_limit: return "controller.torque_limit";
    case StudyField::plant_robot_mass: return "plant.robot.mass";
    case StudyField::plant_robot_inertia: return "plant.robot.inertia";
    case StudyField::plant_robot_wheel_radius: return "plant.robot.wheel_radius";
    case StudyField::plant_robot_track_width: return "plant.robot.track_width";
    case StudyField::plant_sensing_latency: return "plant.sensing.latency";
    case StudyField::plant_sensing_position_noise: return "plant.sensing.position_noise";
    case StudyField::plant_sensing_heading_noise: return "plant.sensing.heading_noise";
    case StudyField::plant_sensing_velocity_noise: return "plant.sensing.velocity_noise";
    case StudyField::plant_actuator_latency: return "plant.actuator.latency";
    case StudyField::plant_actuator_time_constant: return "plant.actuator.time_constant";
    case StudyField::plant_mujoco_timestep: return "plant.mujoco.timestep";
    case StudyField::plant_mujoco_friction: return "plant.mujoco.friction";
    case StudyField::plant_mujoco_wheel_mass: return "plant.mujoco.wheel_mass";
  }
  return "?";
}

std::optional<StudyField> study_field_from_string(std::string_view name) {
  for (StudyField f : kStudyFields) {
    if (name == to_string(f)) return f;
  }
  return std::nullopt;
}

std::optional<double> metric_value(const Metrics& m, int index) {
  std::optional<double> v;
  switch (index) {
    case 0: v = m.mse; break;
    case 1: v = m.rms_position; break;
    case 2: v = m.max_position; break;
    case 3: v = m.rms_heading; break;
    case 4: v = m.iae_position; break;
    case 5: v = m.effort; break;
    case 6: v = m.saturated; break;
    case 7: v = m.wheel_limited; break;
    default: break;
  }
  if (v && !std::isfinite(*v)) v.reset();
  return v;
}

int metric_index(std::string_view name) {
  for (std::size_t i = 0; i < kMetricNames.size(); ++i) {
    if (kMetricNames[i] == name) return static_cast<int>(i);
  }
  return -1;
}

double trial_work(const Study& study) {
  if (study.tune) return tuning_work(study.base);
  return static_cast<double>(sample_count(study.base)) * study.base.substeps;
}

//! A grid field is varied by `choice`, and each value is checked as validate(Config) checks it
//! on the base (a latency must be a multiple of the plant's step).
void validate_on_grid(const Study& study, std::size_t i) {
  const Variation& v = study.variations[i];
  if (!on_a_grid(v.field)) return;
  const std::string where = indexed("variations", i);
  if (v.distribution != Distribution::choice) {
    throw ConfigError(where + ".distribution", where + ": " + to_string(v.field) +
                                                   " takes values on the plant's step grid: vary it by choice, not " +
                                                   to_string(v.distribution));
  }
  for (double value : v.parameters) {
    TrialSetup setup{study.base, real_robot(study.base)};
    set(setup, v.field, value);
    for (const FieldError& e : validation_errors(setup.config)) {
      if (e.field == to_string(v.field)) {
        throw ConfigError(where + ".choice", where + ".choice: " + e.message);
      }
    }
  }
}

void validate(const Study& study) {
  try {
    if (study.tune) {
      validate_for_tuning(study.base);
    } else {
      validate(study.base);
    }
  } catch (const ConfigError& e) {
    throw ConfigError("base." + e.field(), "base." + std::string(e.what()));
  }
  if (study.trials < 1 || study.trials > kMaxStudyTrials) {
    throw ConfigError("trials", "trials must be between 1 and " + std::to_string(kMaxStudyTrials) +
                                    ", got " + std::to_string(study.trials));
  }
  if (!study.tune) {
    require_parameter_count("weights", study.base.controller.kind, study.weights.size());
    for (int i = 0; i < study.weights.size(); ++i) {
      if (!std::isfinite(study.weights[i])) {
        throw ConfigError("weights", indexed("weights", static_cast<std::size_t>(i)) +
                                         " must be a finite number, got " + format(study.weights[i]));
      }
    }
  }
  const double work = study.trials * trial_work(study);
  if (work > kMaxStudySubsteps) {
    throw ConfigError("trials", "the study would integrate " + format(work) + " RK4 substeps (" +
                                    std::to_string(study.trials) + " trials × " + format(trial_work(study)) +
                                    "); the cap is " + format(kMaxStudySubsteps) +
                                    ": lower trials or the work of one trial");
  }
  for (std::size_t i = 0; i < study.variations.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (study.variations[j].field == study.variations[i].field) {
        const std::string field = indexed("variations", i) + ".field";
        throw ConfigError(field, field + ": " + to_string(study.variations[i].field) +
                                     " is already varied by variations[" + std::to_string(j) + "]");
      }
    }
    validate_variation(study.variations[i], i);
    validate_on_grid(study, i);
  }
  for (std::size_t i = 0; i < study.failure.size(); ++i) {
    const FailureLimit& f = study.failure[i];
    if (f.metric < 0 || f.metric >= static_cast<int>(kMetricNames.size())) {
      throw ConfigError("failure", "failure has an unknown metric");
    }
    const std::string field = "failure." + std::string(kMetricNames[f.metric]);
    if (!std::isfinite(f.limit)) {
      throw ConfigError(field, field + " must be a finite number, got " + format(f.limit));
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (study.failure[j].metric == f.metric) throw ConfigError(field, field + " is given twice");
    }
  }
}

std::vector<double> draw_trial(const Study& study, int index) {
  Random random(trial_seed(study.seed, index));
  std::vector<double> values;
  values.reserve(study.variations.size());
  for (const Variation& v : study.variations) values.push_back(draw(v, random));
  return values;
}

TrialSetup apply_values(const Study& study, const std::vector<double>& values) {
  TrialSetup setup{study.base, real_robot(study.base)};
  for (std::size_t i = 0; i < study.variations.size() && i < values.size(); ++i) {
    set(setup, study.variations[i].field, values[i]);
  }
  return setup;
}

TrialResult run_trial(const Study& study, int index, const StudyOptions& options) {
  const RunGrid grid = make_run_grid(study.base);
  return run_trial_on(study, grid, index, options);
}

bool run_study(const Study& study, const StudyOptions& options,
               const std::function<void(const TrialResult&)>& on_trial) {
  const int shards = std::max(options.shards, 1);
  const int shard = options.shard;
  const int count = shard < study.trials ? (study.trials - shard + shards - 1) / shards : 0;
  // The shared pool (leased for the study, like a tuning run's), or one of the study's own.
  std::optional<TaskPool> own;
  std::optional<TaskPool::Lease> lease;
  if (options.pool == nullptr) {
    own.emplace(thread_count(options.threads, count));
  } else {
    lease.emplace(*options.pool);
  }
  TaskPool& pool = own ? *own : *options.pool;
  const int threads = pool.threads();
  const RunGrid grid = make_run_grid(study.base);
  // Chunks keep the memory bounded and let the results stream out in order; inside a chunk the
  // threads take trials one at a time (their costs differ: a diverged trial ends early). A tuned
  // trial takes ~10⁵ times a simulated one, so its chunks are short enough to report often.
  const int chunk = study.tune ? 4 * threads : std::max(64, 16 * threads);
  std::vector<TrialResult> results(static_cast<std::size_t>(std::min(chunk, std::max(count, 1))));
  std::vector<char> done(results.size());
  auto cancelled = [&] { return options.cancel != nullptr && options.cancel->load(std::memory_order_relaxed); };
  for (int begin = 0; begin < count; begin += chunk) {
    const int size = std::min(chunk, count - begin);
    std::fill(done.begin(), done.end(), 0);
    std::atomic<int> next{0};
    pool.run(threads, [&](int) {  // `threads` takers; each takes trials until none is left
      for (int j = next.fetch_add(1); j < size; j = next.fetch_add(1)) {
        if (cancelled()) return;
        const int index = shard + (begin + j) * shards;
        results[j] = run_trial_on(study, grid, index, options);
        done[j] = results[j].outcome != Outcome::cancelled;
      }
    });
    for (int j = 0; j < size; ++j) {
      if (!done[j]) return false;
      on_trial(results[j]);
    }
    if (cancelled()) return false;
  }
  return true;
}

// ---- Summary -------------------------------------------------------------------------------

double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  const double h = (static_cast<double>(sorted.size()) - 1) * p;
  const auto lower = static_cast<std::size_t>(std::floor(h));
  const std::size_t upper = std::min(lower + 1, sorted.size() - 1);
  return sorted[lower] + (h - static_cast<double>(lower)) * (sorted[upper] - sorted[lower]);
}

std::vector<double> average_ranks(const std::vector<double>& values) {
  const std::size_t n = values.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<double> ranks(n);
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && values[order[j + 1]] == values[order[i]]) ++j;
    const double rank = (static_cast<double>(i + j) / 2) + 1;  // ranks i+1 … j+1, averaged
    for (std::size_t k = i; k <= j; ++k) ranks[order[k]] = rank;
    i = j + 1;
  }
  return ranks;
}

std::optional<double> spearman(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size();
  if (n < 2 || b.size() != n) return std::nullopt;
  const std::vector<double> ra = average_ranks(a), rb = average_ranks(b);
  const double mean = (static_cast<double>(n) + 1) / 2;  // of ranks 1 … n, ties or not
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += (ra[i] - mean) * (rb[i] - mean);
    saa += (ra[i] - mean) * (ra[i] - mean);
    sbb += (rb[i] - mean) * (rb[i] - mean);
  }
  if (saa == 0 || sbb == 0) return std::nullopt;
  return sab / std::sqrt(saa * sbb);
}

StudySummary summarize(const std::vector<std::string>& fields, const std::vector<TrialRecord>& records) {
  StudySummary summary;
  summary.trials = static_cast<int>(records.size());
  summary.fields = fields;
  for (const TrialRecord& r : records) summary.failed += r.failed ? 1 : 0;
  for (std::size_t m = 0; m < kMetricNames.size(); ++m) {
    std::vector<double> values;
    for (const TrialRecord& r : records) {
      if (r.metrics[m]) values.push_back(*r.metrics[m]);
    }
    MetricSummary& s = summary.metrics[m];
    s.count = static_cast<int>(values.size());
    if (values.empty()) continue;
    const double n = static_cast<double>(values.size());
    s.mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
    double squares = 0;
    for (double v : values) squares += (v - s.mean) * (v - s.mean);
    s.sd = values.size() > 1 ? std::sqrt(squares / (n - 1)) : 0.0;
    std::sort(values.begin(), values.end());
    s.min = values.front();
    s.max = values.back();
    s.p5 = percentile(values, 0.05);
    s.p50 = percentile(values, 0.50);
    s.p95 = percentile(values, 0.95);
  }
  summary.spearman.resize(fields.size());
  for (std::size_t f = 0; f < fields.size(); ++f) {
    for (std::size_t m = 0; m < kMetricNames.size(); ++m) {
      std::vector<double> a, b;
      for (const TrialRecord& r : records) {
        if (r.metrics[m] && f < r.values.size()) {
          a.push_back(r.values[f]);
          b.push_back(*r.metrics[m]);
        }
      }
      summary.spearman[f][m] = spearman(a, b);
    }
  }
  return summary;
}

}  // namespace cdnc
