#pragma once
// The figures that judge a run (BASELINES.md, "Scorecard"), computed from its rows.

#include <optional>
#include <span>

#include "cdnc/config.hpp"

namespace cdnc {

struct Sample;

//! BASELINES.md's scorecard. e_p(k) = |p_ref(k) − p(k)|; "settled" samples have
//! k·Ts ≥ scorecard.settle_time − 1e-9. The settled figures are empty when none is settled.
struct Metrics {
  double mse = 0;                      ///< mean of c(k) (eq. 21)
  std::optional<double> rms_position;  ///< sqrt(mean over settled k of e_p²) [m]
  std::optional<double> max_position;  ///< max over settled k of e_p [m]
  std::optional<double> rms_heading;   ///< sqrt(mean over settled k of e_θ²) [rad]
  double iae_position = 0;             ///< Σ_k e_p(k) · Ts [m·s]
  double effort = 0;                   ///< mean of τ_r² + τ_l², applied torques [N²·m²]
  double saturated = 0;     ///< fraction of samples whose requested torque exceeded the limit
  double wheel_limited = 0; ///< fraction of samples with |ω_R| or |ω_L| ≥ max_wheel_speed − 1e-9
};

//! The scorecard of `rows` (samples 0 … n−1 of one run). `saturated_samples` counts the rows
//! at which the controller asked for more than the torque limit (the rows hold only the
//! applied torques). With no rows every figure is 0 and the settled ones are empty.
Metrics scorecard(const Config& config, std::span<const Sample> rows, int saturated_samples);

}  // namespace cdnc
