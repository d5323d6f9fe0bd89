// Test driver for check_waypoints.py: the C++ waypoint reference of docs/spec/PATHS.md as
// JSON, until `trajectory.kind: "waypoints"` reaches the configuration and the CLI.
//
//   cdnc_waypoint_reference < cases.json   one answer per case, as a JSON array on stdout
//   cdnc_waypoint_reference --bench        times a 10 000-point path for a 300-sample run
//
// A case: {"trajectory": {points, times?, speed?, interpolation?, closed?, duration?},
//          "sample_time"?, "robot"?: {wheel_radius, track_width, max_wheel_speed}, "horizon"?}.
// An answer: {"knots", "samples", "t", "x_ref" … "wheel_left_ref", "warnings"} for N + horizon
// samples, N = round(duration / sample_time), or {"error": {"field", "message"}}.

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/reference/feasibility.hpp"
#include "cdnc/reference/reference.hpp"
#include "cdnc/reference/reference_steps.hpp"
#include "cdnc/plant/simulation.hpp"
#include "cdnc/reference/waypoints.hpp"

using nlohmann::json;
using namespace cdnc;

namespace {

WaypointPath path_from(const json& trajectory) {
  WaypointPath path;
  for (const auto& p : trajectory.at("points")) path.points.push_back({p.at(0).get<double>(), p.at(1).get<double>()});
  if (trajectory.contains("times")) path.times = trajectory.at("times").get<std::vector<double>>();
  path.speed = trajectory.value("speed", path.speed);
  path.closed = trajectory.value("closed", path.closed);
  path.interpolation =
      trajectory.value("interpolation", std::string("cubic")) == "linear" ? Interpolation::linear : Interpolation::cubic;
  return path;
}

struct Run {
  std::vector<double> knots;
  Reference reference;
  std::vector<Warning> warnings;
};

//! What make_reference will do for the kind: build once, sample N + horizon + 2 positions.
Run run(const WaypointPath& path, const RobotParams& robot, double sample_time, double duration, int horizon) {
  const WaypointSpline spline(path);
  const int run_samples = static_cast<int>(std::lround(duration / sample_time));
  const int samples = run_samples + horizon;
  std::vector<double> x, y;
  spline.sample(sample_time, samples + 2, x, y);
  Run out{spline.knots(), reference_from_positions(x, y, robot, sample_time, samples), {}};
  out.warnings = feasibility_warnings(out.reference, robot, sample_time, run_samples);
  return out;
}

json answer(const json& c) {
  RobotParams robot;
  if (c.contains("robot")) {
    const json& r = c.at("robot");
    robot.wheel_radius = r.value("wheel_radius", robot.wheel_radius);
    robot.track_width = r.value("track_width", robot.track_width);
    robot.max_wheel_speed = r.value("max_wheel_speed", robot.max_wheel_speed);
  }
  const json& trajectory = c.at("trajectory");
  const double sample_time = c.value("sample_time", 0.4);
  try {
    const WaypointPath path = path_from(trajectory);
    validate_waypoints(path);
    const double duration = trajectory.value("duration", waypoint_duration(path));
    const Run r = run(path, robot, sample_time, duration, c.value("horizon", 0));
    const Reference& ref = r.reference;
    std::vector<double> t(ref.size());
    for (int k = 0; k < ref.size(); ++k) t[k] = k * sample_time;
    json warnings = json::array();
    for (const Warning& w : r.warnings) warnings.push_back({{"field", w.field}, {"message", w.message}});
    return {{"knots", r.knots},          {"samples", ref.size()},          {"t", t},
            {"x_ref", ref.x},            {"y_ref", ref.y},                 {"theta_ref", ref.theta},
            {"v_ref", ref.v},            {"omega_ref", ref.omega},         {"wheel_right_ref", ref.wheel_right},
            {"wheel_left_ref", ref.wheel_left}, {"warnings", warnings}};
  } catch (const ConfigError& e) {
    return {{"error", {{"field", e.field()}, {"message", e.what()}}}};
  }
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

//! A 10 000-point closed loop with wiggles (a warehouse lap of 100 m), timed by chord length,
//! against the paper kind's reference for the same 300 samples.
int bench() {
  WaypointPath path;
  path.closed = true;
  path.speed = 0.2;
  for (int i = 0; i < kMaxWaypoints; ++i) {
    const double a = 2 * M_PI * i / kMaxWaypoints;
    const double r = 16 + 0.5 * std::sin(40 * a);
    path.points.push_back({r * std::cos(a), r * std::sin(a)});
  }
  const double sample_time = 0.4;
  const int samples = 300;
  const RobotParams robot;
  // Wall time, and the thread's CPU time, which a machine busy with other jobs inflates less.
  struct Clock {
    double wall, cpu;  // [ms]
    static Clock now() {
      timespec cpu{};
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu);
      const auto wall = std::chrono::steady_clock::now().time_since_epoch();
      return {std::chrono::duration<double, std::milli>(wall).count(), static_cast<double>(cpu.tv_sec) * 1e3 + static_cast<double>(cpu.tv_nsec) * 1e-6};
    }
  };
  std::vector<double> build, sample, total, total_cpu, paper, grid_cpu, paper_grid_cpu;
  double sink = 0;
  // What a run pays: validate() and make_run_grid() (the reference with the online horizon,
  // the warnings and the disturbance table), a waypoint configuration against the paper's.
  Config waypoints;
  waypoints.trajectory.kind = TrajectoryKind::waypoints;
  waypoints.trajectory.waypoints = path;
  waypoints.trajectory.duration = samples * sample_time;
  Config builtin_config;
  builtin_config.trajectory.duration = samples * sample_time;
  for (int rep = 0; rep < 31; ++rep) {
    const Clock g0 = Clock::now();
    validate(waypoints);
    const RunGrid grid = make_run_grid(waypoints, waypoints.tuning.horizon);
    const Clock g1 = Clock::now();
    validate(builtin_config);
    const RunGrid builtin_grid = make_run_grid(builtin_config, builtin_config.tuning.horizon);
    const Clock g2 = Clock::now();
    sink += grid.reference.x.back() + builtin_grid.reference.x.back();
    grid_cpu.push_back(g1.cpu - g0.cpu);
    paper_grid_cpu.push_back(g2.cpu - g1.cpu);
    const Clock t0 = Clock::now();
    const WaypointSpline spline(path);
    const Clock t1 = Clock::now();
    std::vector<double> x, y;
    spline.sample(sample_time, samples + 2, x, y);
    const Reference ref = reference_from_positions(x, y, robot, sample_time, samples);
    const std::vector<Warning> warnings = feasibility_warnings(ref, robot, sample_time, samples);
    const Clock t2 = Clock::now();
    const Reference builtin = make_reference(TrajectoryParams{}, robot, sample_time, samples);
    const Clock t3 = Clock::now();
    sink += ref.theta.back() + builtin.theta.back() + static_cast<double>(warnings.size());
    build.push_back(t1.wall - t0.wall);
    sample.push_back(t2.wall - t1.wall);
    total.push_back(t2.wall - t0.wall);
    total_cpu.push_back(t2.cpu - t0.cpu);
    paper.push_back(t3.wall - t2.wall);
  }
  std::printf(
      "{\"points\": %d, \"samples\": %d, \"build_ms\": %.3f, \"sample_ms\": %.3f, \"total_ms\": %.3f, "
      "\"total_cpu_ms\": %.3f, \"paper_reference_ms\": %.3f, \"run_grid_cpu_ms\": %.3f, "
      "\"paper_run_grid_cpu_ms\": %.3f, \"added_to_a_run_cpu_ms\": %.3f, \"best_added_cpu_ms\": %.3f, \"check\": %.6g}\n",
      kMaxWaypoints, samples, median(build), median(sample), median(total), median(total_cpu), median(paper),
      median(grid_cpu), median(paper_grid_cpu), median(grid_cpu) - median(paper_grid_cpu),
      *std::min_element(grid_cpu.begin(), grid_cpu.end()) -
          *std::min_element(paper_grid_cpu.begin(), paper_grid_cpu.end()),
      sink);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "--bench") return bench();
  try {
    const json cases = json::parse(std::cin);
    json out = json::array();
    for (const json& c : cases) out.push_back(answer(c));
    std::cout << out.dump() << '\n';
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cdnc_waypoint_reference: " << e.what() << '\n';
    return 2;
  }
}
