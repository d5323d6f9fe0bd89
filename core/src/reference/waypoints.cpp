#include "cdnc/reference/waypoints.hpp"

#include <Eigen/Sparse>
#include <algorithm>
#include <charconv>
#include <cmath>

#include "cdnc/config.hpp"
#include "format_number.hpp"

namespace cdnc {
namespace {

using detail::format;

std::string point_field(int i) { return "trajectory.points[" + std::to_string(i) + "]"; }
std::string time_field(int i) { return "trajectory.times[" + std::to_string(i) + "]"; }

double distance(const std::array<double, 2>& a, const std::array<double, 2>& b) {
  return std::hypot(b[0] - a[0], b[1] - a[1]);
}

//! The chords |P_i − P_{i−1}| for i = 1 … n−1 and, closed, |P_0 − P_{n−1}| (segment i's is
//! chords[i]); throws ConfigError for a bad count, a point out of range or too close to the last.
std::vector<double> validated_chords(const WaypointPath& path) {
  const int n = static_cast<int>(path.points.size());
  const int fewest = path.closed ? 3 : 2;
  if (n < fewest || n > kMaxWaypoints) {
    throw ConfigError("trajectory.points", "trajectory.points must have " + std::to_string(fewest) + " to " +
                                               std::to_string(kMaxWaypoints) + " points" +
                                               (path.closed ? " with trajectory.closed" : "") + ", got " +
                                               std::to_string(n));
  }
  const auto require_gap = [&](int i, int previous, double gap) {
    if (gap >= kMinWaypointGap) return;
    throw ConfigError(point_field(i), point_field(i) + " must be at least 1e-9 m from " + point_field(previous) +
                                          (previous == 0 && i > 1 ? " (a closed path returns to its first point by itself)" : "") +
                                          ", got " + format(gap) + " m");
  };
  std::vector<double> chords;
  chords.reserve(n);
  for (int i = 0; i < n; ++i) {
    const auto& p = path.points[i];
    const auto inside = [](double v) { return std::isfinite(v) && std::abs(v) <= kMaxWaypointCoordinate; };
    if (!inside(p[0]) || !inside(p[1])) {
      throw ConfigError(point_field(i), point_field(i) + " must be finite with |x| and |y| at most " +
                                            format(kMaxWaypointCoordinate) + ", got [" + format(p[0]) + ", " +
                                            format(p[1]) + "]");
    }
    if (i == 0) continue;
    chords.push_back(distance(path.points[i - 1], p));
    require_gap(i, i - 1, chords.back());
  }
  if (path.closed) {
    chords.push_back(distance(path.points[n - 1], path.points[0]));
    require_gap(n - 1, 0, chords.back());
  }
  return chords;
}

//! Chord-length knots (PATHS.md, trajectory.speed): t_0 = 0, t_i = t_{i−1} + chord_i / speed.
std::vector<double> chord_knots(const std::vector<double>& chords, double speed) {
  std::vector<double> t(chords.size() + 1);
  t[0] = 0;
  for (std::size_t i = 0; i < chords.size(); ++i) t[i + 1] = t[i] + chords[i] / speed;
  return t;
}

std::vector<double> chords_of(const WaypointPath& path) {
  std::vector<double> chords;
  const std::size_t n = path.points.size();
  for (std::size_t i = 1; i < n; ++i) chords.push_back(distance(path.points[i - 1], path.points[i]));
  if (path.closed && n > 0) chords.push_back(distance(path.points[n - 1], path.points[0]));
  return chords;
}

void validate_times(const WaypointPath& path) {
  const int n = static_cast<int>(path.points.size());
  const int expected = n + (path.closed ? 1 : 0);
  const std::vector<double>& times = *path.times;
  const int count = static_cast<int>(times.size());
  if (count != expected) {
    throw ConfigError("trajectory.times",
                      "trajectory.times must have " + std::to_string(expected) +
                          (path.closed ? " values (one per point, then the period)" : " values (one per point)") +
                          ", got " + std::to_string(count));
  }
  for (int i = 0; i < count; ++i) {
    const double t = times[i];
    if (!std::isfinite(t)) throw ConfigError(time_field(i), time_field(i) + " must be a finite number, got " + format(t));
    if (i == 0 && t != 0) throw ConfigError(time_field(0), time_field(0) + " must be 0, got " + format(t));
    if (i > 0 && !(t > times[i - 1])) {
      throw ConfigError(time_field(i), time_field(i) + " must be greater than " + time_field(i - 1) + " (" +
                                           format(times[i - 1]) + "), got " + format(t));
    }
    if (t > kMaxWaypointTime) {
      throw ConfigError(time_field(i), time_field(i) + " must be at most " + format(kMaxWaypointTime) + ", got " +
                                           format(t));
    }
  }
}

//! Chord-length knots can still fail to increase where a step of 1e-9 m at a high speed is below
//! the rounding of a large t; such a step is the later point's fault.
void validate_chord_knots(const WaypointPath& path, const std::vector<double>& t) {
  const int n = static_cast<int>(path.points.size());
  for (int i = 1; i < static_cast<int>(t.size()); ++i) {
    if (!std::isfinite(t[i])) {
      throw ConfigError("trajectory.speed", "trajectory.speed " + format(path.speed) +
                                                " makes the knot times infinite; give a larger speed or trajectory.times");
    }
    if (!(t[i] > t[i - 1])) {
      const int point = i < n ? i : 0;
      throw ConfigError(point_field(point), point_field(point) + " is so close to the point before it that its knot time " +
                                                format(t[i]) + " s does not increase at trajectory.speed " +
                                                format(path.speed) + "; move the points apart or give trajectory.times");
    }
  }
}

//! The knots of a path, validating every field on the way (one pass over the points).
std::vector<double> checked_knots(const WaypointPath& path) {
  const std::vector<double> chords = validated_chords(path);
  if (!std::isfinite(path.speed) || !(path.speed > 0 && path.speed <= kMaxWaypointSpeed)) {
    throw ConfigError("trajectory.speed", "trajectory.speed must be greater than 0 and at most " +
                                              format(kMaxWaypointSpeed) + ", got " + format(path.speed));
  }
  if (path.times) {
    validate_times(path);
    return *path.times;
  }
  std::vector<double> t = chord_knots(chords, path.speed);
  validate_chord_knots(path, t);
  return t;
}

//! Fills the second derivatives M_i of the cubic spline through (t_i, X_i) and (t_i, Y_i), the
//! entries [2] and [3] of each knot (both 0 on entry). Natural: M_0 = M_m = 0 and the interior
//! rows are the tridiagonal system
//!   h_{i−1} M_{i−1} + 2 (h_{i−1} + h_i) M_i + h_i M_{i+1} = 6 (δ_i − δ_{i−1}),  δ_i = ΔX_i / h_i.
//! Periodic: the same rows for i = 0 … m−1 with indices mod m (M_m = M_0), a cyclic system.
//! Both matrices are symmetric and strictly diagonally dominant, so a sparse LDLᵀ solves them.
void solve_second_derivatives(const std::vector<double>& t, std::vector<std::array<double, 4>>& knot, bool periodic) {
  const int m = static_cast<int>(t.size()) - 1;
  const int first = periodic ? 0 : 1;  // the first unknown's knot
  const int unknowns = periodic ? m : m - 1;
  if (unknowns <= 0) return;  // two knots, natural: the straight segment
  const auto h = [&](int i) { return t[(i + m) % m + 1] - t[(i + m) % m]; };
  const auto slope = [&](int axis, int i) {
    const int j = (i + m) % m;
    return (knot[j + 1][axis] - knot[j][axis]) / (t[j + 1] - t[j]);
  };

  // The lower triangle only (all LDLᵀ reads), written column by column into a reserved
  // matrix: no triplet list and no transposing copy (a 10 000-point path is a run's cost).
  Eigen::SparseMatrix<double> a(unknowns, unknowns);
  a.reserve(Eigen::VectorXi::Constant(unknowns, periodic ? 3 : 2));
  Eigen::MatrixX2d second(unknowns, 2);  // the right-hand sides, then the solution
  for (int row = 0; row < unknowns; ++row) {
    const int i = row + first;
    a.insert(row, row) = 2 * (h(i - 1) + h(i));
    if (row + 1 < unknowns) a.insert(row + 1, row) = h(i);
    second(row, 0) = 6 * (slope(0, i) - slope(0, i - 1));
    second(row, 1) = 6 * (slope(1, i) - slope(1, i - 1));
  }
  if (periodic) a.coeffRef(m - 1, 0) += h(-1);  // the cycle: M_{m−1} beside M_0 (m ≥ 3)
  a.makeCompressed();
  // Natural ordering: a tridiagonal matrix factors without fill-in, a cyclic one fills only its
  // last row, so the solve is O(m); AMD ordering would cost more than the solve itself.
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::NaturalOrdering<int>> solver(a);
  second = solver.solve(second);
  for (int row = 0; row < unknowns; ++row) {
    knot[row + first][2] = second(row, 0);
    knot[row + first][3] = second(row, 1);
  }
  if (periodic) knot[m] = {knot[m][0], knot[m][1], knot[0][2], knot[0][3]};
}

}  // namespace

WaypointPath example_waypoint_path() {
  WaypointPath path;
  path.points = {{0, 0}, {2, 0}, {3, 0.75}, {4, 1.5}, {6, 1.5}};
  return path;
}

void validate_waypoints(const WaypointPath& path) { checked_knots(path); }

std::vector<double> waypoint_knots(const WaypointPath& path) {
  return path.times ? *path.times : chord_knots(chords_of(path), path.speed);
}

double waypoint_duration(const WaypointPath& path) {
  const std::vector<double> t = waypoint_knots(path);
  return t.empty() ? 0.0 : t.back();  // 0 only for an invalid path, which validation refuses
}

WaypointSpline::WaypointSpline(const WaypointPath& path)
    : knots_(checked_knots(path)), closed_(path.closed) {
  const std::size_t n = path.points.size();
  knot_.resize(knots_.size());
  for (std::size_t i = 0; i < n; ++i) knot_[i] = {path.points[i][0], path.points[i][1], 0, 0};
  if (closed_) knot_[n] = knot_[0];  // P_0 again at t_m = T
  if (path.interpolation == Interpolation::cubic) solve_second_derivatives(knots_, knot_, closed_);
}

WaypointSpline::Cubic WaypointSpline::cubic(int i, int axis) const {
  const double h = knots_[i + 1] - knots_[i];
  const double v = knot_[i][axis], w = knot_[i + 1][axis];
  const double mi = knot_[i][axis + 2], mj = knot_[i + 1][axis + 2];
  return {v, (w - v) / h - h * (2 * mi + mj) / 6, mi / 2, (mj - mi) / (6 * h)};
}

bool WaypointSpline::locate(double t, int& segment, double& s) const {
  const int m = static_cast<int>(knots_.size()) - 1;
  double tau = t;
  if (closed_) {
    tau = std::fmod(t, end_time());
    if (tau < 0) tau += end_time();
  } else if (t > end_time() || t < knots_[0]) {
    return false;
  }
  // A time at a knot belongs to the segment that starts there, the last knot to the last one.
  const auto after = std::upper_bound(knots_.begin(), knots_.end(), tau);
  segment = std::clamp(static_cast<int>(after - knots_.begin()) - 1, 0, m - 1);
  s = tau - knots_[segment];
  return true;
}

std::array<double, 2> WaypointSpline::position(double t) const {
  // At and past an open end exactly the last point, not the last cubic's rounding of it: a zero
  // step must stay zero there (PATHS.md's heading rule), however large the coordinates.
  if (!closed_ && t >= end_time()) return {knot_.back()[0], knot_.back()[1]};
  int i = 0;
  double s = 0;
  if (!locate(t, i, s)) return {knot_[0][0], knot_[0][1]};
  const auto at = [s](const Cubic& c) { return c.a + s * (c.b + s * (c.c + s * c.d)); };
  return {at(cubic(i, 0)), at(cubic(i, 1))};
}

std::array<double, 2> WaypointSpline::velocity(double t) const {
  int i = 0;
  double s = 0;
  if (!locate(t, i, s)) return {0, 0};
  const auto at = [s](const Cubic& c) { return c.b + s * (2 * c.c + s * 3 * c.d); };
  return {at(cubic(i, 0)), at(cubic(i, 1))};
}

std::array<double, 2> WaypointSpline::acceleration(double t) const {
  int i = 0;
  double s = 0;
  if (!locate(t, i, s)) return {0, 0};
  const auto at = [s](const Cubic& c) { return 2 * c.c + 6 * c.d * s; };
  return {at(cubic(i, 0)), at(cubic(i, 1))};
}

void WaypointSpline::sample(double sample_time, int count, std::vector<double>& x, std::vector<double>& y) const {
  x.resize(count);
  y.resize(count);
  for (int k = 0; k < count; ++k) {
    const auto p = position(k * sample_time);
    x[k] = p[0];
    y[k] = p[1];
  }
}

// ---- CSV (PATHS.md, "CSV") ----

namespace {

std::string_view trim(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  for (;;) {
    const auto comma = line.find(',');
    fields.push_back(trim(line.substr(0, comma)));
    if (comma == std::string_view::npos) return fields;
    line.remove_prefix(comma + 1);
  }
}

//! The whole field a finite number (an optional leading '+', as a spreadsheet may write it).
bool parse_number(std::string_view field, double& value) {
  if (field.size() > 1 && field[0] == '+' && field[1] != '-') field.remove_prefix(1);
  const char* end = field.data() + field.size();
  const auto [stop, error] = std::from_chars(field.data(), end, value);
  return error == std::errc() && stop == end && std::isfinite(value);
}

//! The line as the error quotes it, cut short so a huge line does not flood the message.
std::string quoted(std::string_view line) {
  constexpr std::size_t kLongest = 80;
  return "\"" + std::string(line.substr(0, kLongest)) + (line.size() > kLongest ? "..." : "") + "\"";
}

bool is_header(const std::vector<std::string_view>& fields) {
  const auto lower = [](std::string_view f) {
    std::string out(f);
    for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
  };
  if (fields.size() == 2) return lower(fields[0]) == "x" && lower(fields[1]) == "y";
  if (fields.size() == 3) return lower(fields[0]) == "t" && lower(fields[1]) == "x" && lower(fields[2]) == "y";
  return false;
}

}  // namespace

WaypointCsv parse_waypoint_csv(std::string_view text) {
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);  // a UTF-8 byte-order mark
  WaypointCsv csv;
  std::size_t columns = 0;  // fixed by the column names or the first point
  int columns_line = 0;
  bool first = true;
  int number = 0;
  for (std::size_t start = 0; start < text.size();) {
    ++number;
    const std::size_t newline = std::min(text.find('\n', start), text.size());
    const std::string_view line = trim(text.substr(start, newline - start));
    start = newline + 1;
    if (line.empty() || line.front() == '#') continue;
    const std::vector<std::string_view> fields = split_fields(line);
    if (first && is_header(fields)) {
      first = false;
      columns = fields.size();
      columns_line = number;
      continue;
    }
    first = false;
    double values[3] = {0, 0, 0};
    bool numbers = fields.size() == 2 || fields.size() == 3;
    for (std::size_t i = 0; numbers && i < fields.size(); ++i) numbers = parse_number(fields[i], values[i]);
    if (!numbers) {
      throw CsvError(number, "line " + std::to_string(number) + ": expected 2 or 3 numbers, got " + quoted(line));
    }
    if (columns == 0) {
      columns = fields.size();
      columns_line = number;
    } else if (fields.size() != columns) {
      throw CsvError(number, "line " + std::to_string(number) + ": expected " + std::to_string(columns) +
                                 " numbers, as on line " + std::to_string(columns_line) + ", got " + quoted(line));
    }
    if (columns == 3) {
      csv.times.push_back(values[0]);
      csv.points.push_back({values[1], values[2]});
    } else {
      csv.points.push_back({values[0], values[1]});
    }
    csv.lines.push_back(number);
  }
  return csv;
}

WaypointPath waypoint_path_from_csv(std::string_view text, bool closed, Interpolation interpolation, double speed) {
  WaypointCsv csv = parse_waypoint_csv(text);
  WaypointPath path;
  path.closed = closed;
  path.interpolation = interpolation;
  path.speed = speed;
  const auto returns = [&] {
    return csv.points.size() >= 2 && distance(csv.points.front(), csv.points.back()) < kMinWaypointGap;
  };
  if (closed && !csv.times.empty()) {
    // The period is the time of a last line back at the first point.
    if (!returns()) {
      const int line = csv.lines.empty() ? 0 : csv.lines.back();
      throw CsvError(line, "line " + std::to_string(line) +
                               ": a closed path with times must end with a line back at its first point, "
                               "whose time is the period");
    }
    path.times = std::move(csv.times);
    csv.points.pop_back();
  } else if (closed && returns()) {
    csv.points.pop_back();  // a closed path given with its first point repeated at the end
  } else if (!csv.times.empty()) {
    path.times = std::move(csv.times);
  }
  path.points = std::move(csv.points);
  return path;
}

const char* to_string(Interpolation interpolation) {
  return interpolation == Interpolation::linear ? "linear" : "cubic";
}

}  // namespace cdnc
