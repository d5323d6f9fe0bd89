#include "cdnc/waypoints.hpp"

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

void require_gap(const WaypointPath& path, int i, int previous) {
  const double gap = distance(path.points[previous], path.points[i]);
  if (!(gap >= kMinWaypointGap)) {
    throw ConfigError(point_field(i), point_field(i) + " must be at least 1e-9 m from " + point_field(previous) +
                                          (previous == 0 && i > 1 ? " (a closed path returns to its first point by itself)"
                                                                  : "") +
                                          ", got " + format(gap) + " m");
  }
}

void validate_points(const WaypointPath& path) {
  const int n = static_cast<int>(path.points.size());
  const int fewest = path.closed ? 3 : 2;
  if (n < fewest || n > kMaxWaypoints) {
    throw ConfigError("trajectory.points", "trajectory.points must have " + std::to_string(fewest) + " to " +
                                               std::to_string(kMaxWaypoints) + " points" +
                                               (path.closed ? " with trajectory.closed" : "") + ", got " +
                                               std::to_string(n));
  }
  for (int i = 0; i < n; ++i) {
    const auto& p = path.points[i];
    const auto inside = [](double v) { return std::isfinite(v) && std::abs(v) <= kMaxWaypointCoordinate; };
    if (!inside(p[0]) || !inside(p[1])) {
      throw ConfigError(point_field(i), point_field(i) + " must be finite with |x| and |y| at most " +
                                            format(kMaxWaypointCoordinate) + ", got [" + format(p[0]) + ", " +
                                            format(p[1]) + "]");
    }
    if (i > 0) require_gap(path, i, i - 1);
  }
  if (path.closed) require_gap(path, n - 1, 0);
}

void validate_times(const WaypointPath& path) {
  const int n = static_cast<int>(path.points.size());
  const int expected = n + (path.closed ? 1 : 0);
  const int count = static_cast<int>(path.times.size());
  if (count != expected) {
    throw ConfigError("trajectory.times",
                      "trajectory.times must have " + std::to_string(expected) +
                          (path.closed ? " values (one per point, then the period)" : " values (one per point)") +
                          ", got " + std::to_string(count));
  }
  for (int i = 0; i < count; ++i) {
    const double t = path.times[i];
    if (!std::isfinite(t)) throw ConfigError(time_field(i), time_field(i) + " must be a finite number, got " + format(t));
    if (i == 0 && t != 0) throw ConfigError(time_field(0), time_field(0) + " must be 0, got " + format(t));
    if (i > 0 && !(t > path.times[i - 1])) {
      throw ConfigError(time_field(i), time_field(i) + " must be greater than " + time_field(i - 1) + " (" +
                                           format(path.times[i - 1]) + "), got " + format(t));
    }
    if (t > kMaxWaypointTime) {
      throw ConfigError(time_field(i), time_field(i) + " must be at most " + format(kMaxWaypointTime) + ", got " +
                                           format(t));
    }
  }
}

//! Chord-length knots (PATHS.md, trajectory.speed); unchecked.
std::vector<double> chord_knots(const WaypointPath& path) {
  const int n = static_cast<int>(path.points.size());
  std::vector<double> t(n + (path.closed ? 1 : 0));
  t[0] = 0;
  for (int i = 1; i < n; ++i) t[i] = t[i - 1] + distance(path.points[i - 1], path.points[i]) / path.speed;
  if (path.closed) t[n] = t[n - 1] + distance(path.points[n - 1], path.points[0]) / path.speed;
  return t;
}

//! Chord-length knots can still fail to increase where a step of 1e-9 m at a high speed is below
//! the rounding of a large t; such a step is the later point's fault.
void validate_chord_knots(const WaypointPath& path) {
  const std::vector<double> t = chord_knots(path);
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

//! The knot values of one coordinate: the points, and P_0 again when closed.
std::vector<double> knot_values(const WaypointPath& path, int axis) {
  std::vector<double> v;
  v.reserve(path.points.size() + 1);
  for (const auto& p : path.points) v.push_back(p[axis]);
  if (path.closed) v.push_back(path.points[0][axis]);
  return v;
}

//! Second derivatives M_0 … M_m of the cubic spline through (t_i, X_i) and (t_i, Y_i), columns x
//! and y. Natural: M_0 = M_m = 0 and the interior rows are the tridiagonal system
//! h_{i−1} M_{i−1} + 2 (h_{i−1} + h_i) M_i + h_i M_{i+1} = 6 (δ_i − δ_{i−1}), δ_i = ΔX_i / h_i.
//! Periodic: the same rows for i = 0 … m−1 with indices mod m (M_m = M_0), a cyclic system.
//! Both matrices are symmetric and strictly diagonally dominant, so a sparse LDLᵀ solves them.
Eigen::MatrixX2d second_derivatives(const std::vector<double>& t, const std::vector<double>& x,
                                    const std::vector<double>& y, bool periodic) {
  const int m = static_cast<int>(t.size()) - 1;
  Eigen::MatrixX2d second = Eigen::MatrixX2d::Zero(m + 1, 2);
  const int first = periodic ? 0 : 1;  // the first unknown's knot
  const int unknowns = periodic ? m : m - 1;
  if (unknowns <= 0) return second;  // two knots, natural: the straight segment
  const auto h = [&](int i) { return t[(i + m) % m + 1] - t[(i + m) % m]; };
  const auto slope = [&](const std::vector<double>& v, int i) {
    const int j = (i + m) % m;
    return (v[j + 1] - v[j]) / (t[j + 1] - t[j]);
  };

  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(3 * unknowns);
  Eigen::MatrixX2d rhs(unknowns, 2);
  for (int row = 0; row < unknowns; ++row) {
    const int i = row + first;
    entries.emplace_back(row, row, 2 * (h(i - 1) + h(i)));
    if (periodic) {
      entries.emplace_back(row, (row + m - 1) % m, h(i - 1));
      entries.emplace_back(row, (row + 1) % m, h(i));
    } else {
      if (row > 0) entries.emplace_back(row, row - 1, h(i - 1));
      if (row + 1 < unknowns) entries.emplace_back(row, row + 1, h(i));
    }
    rhs(row, 0) = 6 * (slope(x, i) - slope(x, i - 1));
    rhs(row, 1) = 6 * (slope(y, i) - slope(y, i - 1));
  }
  Eigen::SparseMatrix<double> a(unknowns, unknowns);
  a.setFromTriplets(entries.begin(), entries.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(a);
  const Eigen::MatrixX2d solved = solver.solve(rhs);
  second.middleRows(first, unknowns) = solved;
  if (periodic) second.row(m) = second.row(0);
  return second;
}

}  // namespace

void validate_waypoints(const WaypointPath& path) {
  validate_points(path);
  if (!std::isfinite(path.speed) || !(path.speed > 0 && path.speed <= kMaxWaypointSpeed)) {
    throw ConfigError("trajectory.speed", "trajectory.speed must be greater than 0 and at most " +
                                              format(kMaxWaypointSpeed) + ", got " + format(path.speed));
  }
  if (path.times.empty()) {
    validate_chord_knots(path);
  } else {
    validate_times(path);
  }
}

std::vector<double> waypoint_knots(const WaypointPath& path) {
  return path.times.empty() ? chord_knots(path) : path.times;
}

double waypoint_duration(const WaypointPath& path) { return waypoint_knots(path).back(); }

WaypointSpline::WaypointSpline(const WaypointPath& path) : closed_(path.closed) {
  validate_waypoints(path);
  knots_ = waypoint_knots(path);
  const std::vector<double> x = knot_values(path, 0);
  const std::vector<double> y = knot_values(path, 1);
  const int m = static_cast<int>(knots_.size()) - 1;
  const bool cubic = path.interpolation == Interpolation::cubic;
  const Eigen::MatrixX2d second =
      cubic ? second_derivatives(knots_, x, y, path.closed) : Eigen::MatrixX2d::Zero(m + 1, 2);
  last_ = {x[m], y[m]};
  x_.resize(m);
  y_.resize(m);
  for (int i = 0; i < m; ++i) {
    const double h = knots_[i + 1] - knots_[i];
    const auto segment = [&](const std::vector<double>& v, int axis) {
      const double mi = second(i, axis), mj = second(i + 1, axis);
      return Cubic{v[i], (v[i + 1] - v[i]) / h - h * (2 * mi + mj) / 6, mi / 2, (mj - mi) / (6 * h)};
    };
    x_[i] = segment(x, 0);
    y_[i] = segment(y, 1);
  }
}

bool WaypointSpline::locate(double t, int& segment, double& s) const {
  const int m = static_cast<int>(x_.size());
  double tau = t;
  if (closed_) {
    tau = std::fmod(t, end_time());
    if (tau < 0) tau += end_time();
  } else if (t > end_time()) {
    segment = m - 1;
    s = knots_[m] - knots_[m - 1];
    return false;
  } else if (t < knots_[0]) {
    segment = 0;
    s = 0;
    return false;
  }
  // A time at a knot belongs to the segment that starts there, the last knot to the last one.
  const auto after = std::upper_bound(knots_.begin(), knots_.end(), tau);
  segment = std::clamp(static_cast<int>(after - knots_.begin()) - 1, 0, m - 1);
  s = tau - knots_[segment];
  return true;
}

std::array<double, 2> WaypointSpline::position(double t) const {
  int i = 0;
  double s = 0;
  if (!locate(t, i, s)) return t > end_time() ? last_ : std::array<double, 2>{x_[0].a, y_[0].a};
  const auto at = [s](const Cubic& c) { return c.a + s * (c.b + s * (c.c + s * c.d)); };
  return {at(x_[i]), at(y_[i])};
}

std::array<double, 2> WaypointSpline::velocity(double t) const {
  int i = 0;
  double s = 0;
  if (!locate(t, i, s)) return {0, 0};
  const auto at = [s](const Cubic& c) { return c.b + s * (2 * c.c + s * 3 * c.d); };
  return {at(x_[i]), at(y_[i])};
}

std::array<double, 2> WaypointSpline::acceleration(double t) const {
  int i = 0;
  double s = 0;
  if (!locate(t, i, s)) return {0, 0};
  return {2 * x_[i].c + 6 * x_[i].d * s, 2 * y_[i].c + 6 * y_[i].d * s};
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
  const auto returns = [&] { return csv.points.size() >= 2 && distance(csv.points.front(), csv.points.back()) < kMinWaypointGap; };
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
  } else {
    path.times = std::move(csv.times);
  }
  path.points = std::move(csv.points);
  return path;
}

const char* to_string(Interpolation interpolation) {
  return interpolation == Interpolation::linear ? "linear" : "cubic";
}

}  // namespace cdnc
