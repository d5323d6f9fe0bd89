#include "cdnc/controllers/scorecard.hpp"

#include <algorithm>
#include <cmath>

#include "cdnc/plant/simulation.hpp"

namespace cdnc {

Metrics scorecard(const Config& config, std::span<const Sample> rows, int saturated_samples) {
  Metrics m;
  if (rows.empty()) return m;
  const double ts = config.sample_time;
  const double settle = config.scorecard.settle_time - 1e-9;  // a boundary sample is settled
  const double wheel_limit = config.robot.max_wheel_speed - 1e-9;
  double cost = 0, position_sum = 0, effort = 0;
  double settled_position_sq = 0, settled_heading_sq = 0, settled_max = 0;
  int settled = 0, wheel_limited = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Sample& row = rows[k];
    const double e_p = std::hypot(row.x_ref - row.x, row.y_ref - row.y);
    cost += row.cost;
    position_sum += e_p;
    effort += row.tau_right * row.tau_right + row.tau_left * row.tau_left;
    if (std::abs(row.wheel_right) >= wheel_limit || std::abs(row.wheel_left) >= wheel_limit) {
      ++wheel_limited;
    }
    if (static_cast<double>(k) * ts >= settle) {
      ++settled;
      settled_position_sq += e_p * e_p;
      settled_heading_sq += row.e_theta * row.e_theta;
      settled_max = std::max(settled_max, e_p);
    }
  }
  const double n = static_cast<double>(rows.size());
  m.mse = cost / n;
  if (settled > 0) {
    m.rms_position = std::sqrt(settled_position_sq / settled);
    m.max_position = settled_max;
    m.rms_heading = std::sqrt(settled_heading_sq / settled);
  }
  m.iae_position = position_sum * ts;
  m.effort = effort / n;
  m.saturated = saturated_samples / n;
  m.wheel_limited = wheel_limited / n;
  return m;
}

}  // namespace cdnc
