#pragma once
// The user's own path (docs/spec/PATHS.md, `trajectory.kind: "waypoints"`):
// - WaypointPath: the fields as the user gives them (points, times or speed, interpolation,
//   closed), plain data with PATHS.md's defaults; validate_waypoints() checks them.
// - WaypointSpline: the knots and the spline of x(t) and y(t) through them, built once per run
//   (natural or periodic spline through Eigen's sparse LDLᵀ, or linear) and evaluated at any
//   t ≥ 0, past the end too (a closed path laps, an open one rests at its last point).
// - parse_waypoint_csv(): PATHS.md's text form, errors naming the line.
// Only standard headers here, so that config.hpp can hold a WaypointPath by value.

#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace cdnc {

//! Limits of PATHS.md's field table.
inline constexpr int kMaxWaypoints = 10000;
inline constexpr double kMaxWaypointCoordinate = 1e6; ///< |x|, |y| [m]
inline constexpr double kMinWaypointGap = 1e-9;       ///< between consecutive points [m]
inline constexpr double kMaxWaypointTime = 1e6;       ///< a knot time [s]
inline constexpr double kMaxWaypointSpeed = 1000.0;   ///< [m/s]

enum class Interpolation { cubic, linear };

struct WaypointPath {
  std::vector<std::array<double, 2>> points; ///< P_i = [x, y] [m]; 2 … 10 000 (3 with closed)
  //! Knot times [s]: left out (the default), they come from `speed` by chord length; given, one
  //! per point, and with `closed` one more, the period T (the return to P_0). Given empty is an
  //! error, as in JSON `"times": []`.
  std::optional<std::vector<double>> times;
  double speed = 0.2;                                 ///< [m/s], used only without times
  Interpolation interpolation = Interpolation::cubic; ///< cubic: natural (open) or periodic
  bool closed = false; ///< true: returns to P_0 at the last knot T and repeats with period T
};

//! An example path, examples/paths/lane-change.csv (open, by speed): what
//! `GET /api/config?trajectory=waypoints` and `cdnc config --trajectory waypoints` fill in, as a
//! waypoint path has no default points.
WaypointPath example_waypoint_path();

//! Throws ConfigError for the first invalid field; the field names the index of a bad point or
//! time (`trajectory.points[3]`, `trajectory.times[2]`) and the message the value and the rule.
void validate_waypoints(const WaypointPath& path);

//! Knot times t_0 … t_m [s] of a valid path: `times` as given, or t_0 = 0 and
//! t_i = t_{i−1} + |P_i − P_{i−1}| / speed (and, with closed, one more knot back to P_0).
std::vector<double> waypoint_knots(const WaypointPath& path);

//! A path's default trajectory.duration: its last knot t_end (the period when closed) [s];
//! safe to call before validation (0 where there is no knot).
double waypoint_duration(const WaypointPath& path);

//! x(t), y(t) of a valid path: the knots with their values and second derivatives, so segment i
//! is the cubic X(t) = a_i + b_i s + c_i s² + d_i s³ with s = t − t_i (c = d = 0 when linear).
class WaypointSpline {
 public:
  //! Validates the path (ConfigError as validate_waypoints) and solves the spline once.
  explicit WaypointSpline(const WaypointPath& path);

  //! The position at time t [s]: closed, X(t mod T); open, X_0 before t_0 and X_m after t_end.
  std::array<double, 2> position(double t) const;
  //! The first and second time derivative at t (inside the knots; zero where the path rests).
  std::array<double, 2> velocity(double t) const;
  std::array<double, 2> acceleration(double t) const;

  const std::vector<double>& knots() const { return knots_; }
  double end_time() const { return knots_.back(); } ///< t_end = t_m [s]
  bool closed() const { return closed_; }

  //! p_k = position(k · sample_time) for k = 0 … count−1, as two columns.
  void sample(double sample_time, int count, std::vector<double>& x, std::vector<double>& y) const;

 private:
  struct Cubic {
    double a, b, c, d;
  };
  //! Segment i's cubic of one axis (0: x, 1: y), from its knots' values and second derivatives.
  Cubic cubic(int i, int axis) const;
  //! The segment of t (wrapped into [t_0, t_m] when closed) and s = t − t_i; false outside an
  //! open path's knots, where it rests.
  bool locate(double t, int& segment, double& s) const;

  std::vector<double> knots_;
  //! Per knot: X_i, Y_i [m] and the second derivatives M_i of x and y [m/s²] (0 when linear).
  std::vector<std::array<double, 4>> knot_;
  bool closed_ = false;
};

//! A CSV path: `x,y` or `t,x,y` lines (times empty for the first form).
struct WaypointCsv {
  std::vector<std::array<double, 2>> points; ///< [m]
  std::vector<double> times;                 ///< [s], one per point, or empty
  std::vector<int> lines;                    ///< each point's line number (1-based)
};

//! A CSV line that is not a point; what() reads `line 7: expected 2 or 3 numbers, got "1.0,abc"`.
class CsvError : public std::invalid_argument {
 public:
  CsvError(int line, const std::string& message) : std::invalid_argument(message), line_(line) {}
  int line() const { return line_; } ///< 1-based
 private:
  int line_;
};

//! PATHS.md's CSV: one point a line, `x,y` or `t,x,y` (every line alike), an optional first line
//! of column names (`x,y` or `t,x,y`, any case), `#` comment lines and blank lines skipped, spaces around
//! a field and a trailing CR allowed. Throws CsvError naming the first bad line. The counts and
//! values are checked later, by validate_waypoints.
WaypointCsv parse_waypoint_csv(std::string_view text);

//! A path from CSV text. With times and `closed`, the last line must return to the first point:
//! its time is the period T and the point itself is dropped (CsvError naming that line if not);
//! without times a last line back at the first point is dropped too. Not validated: call
//! validate_waypoints or build a WaypointSpline (parse_waypoint_csv's `lines` maps an index back).
WaypointPath waypoint_path_from_csv(std::string_view text, bool closed,
                                    Interpolation interpolation = Interpolation::cubic,
                                    double speed = 0.2);

const char* to_string(Interpolation interpolation);

}  // namespace cdnc
