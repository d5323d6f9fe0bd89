#pragma once
// The prediction model (cdnc/prediction.hpp) for L robots at once, one per lane. With L = 1 it
// is PredictionModel::advance itself; the batch kernels use it with L = 4 or 8.

#include <cmath>

#include "cdnc/plant/prediction.hpp"
#include "kernels/lanes.hpp"

namespace cdnc::detail {

template <int L>
struct LaneState {
  using Real = lanes::Real<L>;
  Real x, y, theta, v, omega;
  Real cos, sin;  ///< of theta, carried along (Heading)
};

template <int L>
struct LaneHeading {
  lanes::Real<L> cos, sin;
};

//! The largest turn rotation() computes by its polynomials.
constexpr double kPolynomialTurn = 0.3;

//! cos δ and sin δ by Taylor polynomials (exact to rounding for |δ| ≤ kPolynomialTurn, the
//! size of one substep's turn), the library in the lanes beyond; `kNarrow`: no lane is beyond.
template <int L, bool kNarrow = false>
CDNC_LANES_INLINE LaneHeading<L> rotation(lanes::Real<L> delta) {
  const lanes::Real<L> z = delta * delta;
  LaneHeading<L> r;
  r.sin = delta * (1 + z * (-1.0 / 6 + z * (1.0 / 120 + z * (-1.0 / 5040 + z * (1.0 / 362880 + z * (-1.0 / 39916800))))));
  r.cos = 1 + z * (-0.5 + z * (1.0 / 24 + z * (-1.0 / 720 + z * (1.0 / 40320 + z * (-1.0 / 3628800 + z * (1.0 / 479001600))))));
  if constexpr (kNarrow) return r;
  const lanes::Mask<L> wide = lanes::abs<L>(delta) > kPolynomialTurn;
  if (lanes::any<L>(wide)) {
    for (int l = 0; l < L; ++l) {
      if (wide[l]) {
        r.cos[l] = std::cos(delta[l]);
        r.sin[l] = std::sin(delta[l]);
      }
    }
  }
  return r;
}

template <int L>
CDNC_LANES_INLINE LaneHeading<L> rotate(const LaneHeading<L>& base, const LaneHeading<L>& by) {
  return {base.cos * by.cos - base.sin * by.sin, base.sin * by.cos + base.cos * by.sin};
}

template <int L>
CDNC_LANES_INLINE LaneHeading<L> doubled(const LaneHeading<L>& r) {
  return {r.cos * r.cos - r.sin * r.sin, 2 * r.sin * r.cos};
}

//! Each wheel's speed clamped to ±max_wheel_speed, v and ω recomputed in the lanes that
//! exceeded it (the others keep theirs bit for bit). A branch, not a select, when no lane
//! exceeds (the common case): then v and ω do not wait on the comparison, which takes the
//! clamp off the substeps' chain of dependent operations.
template <int L>
CDNC_LANES_INLINE void clamp_wheels(const PredictionModel& m, LaneState<L>& s) {
  using Real = lanes::Real<L>;
  const Real right = (s.v + s.omega * m.half_track) * m.inv_radius;
  const Real left = (s.v - s.omega * m.half_track) * m.inv_radius;
  const double max = m.max_wheel_speed;
  const lanes::Mask<L> outside = (lanes::abs<L>(right) > max) | (lanes::abs<L>(left) > max) |
                                 (right != right) | (left != left);
  if (!lanes::any<L>(outside)) return;
  const Real right_clamped = lanes::fclamp<L>(right, -max, max);
  const Real left_clamped = lanes::fclamp<L>(left, -max, max);
  s.v = outside ? m.half_radius * (right_clamped + left_clamped) : s.v;
  s.omega = outside ? m.radius_over_track * (right_clamped - left_clamped) : s.omega;
}

//! Whether, in every lane, no substep of the sample can turn by more than kPolynomialTurn or
//! reach the wheel limit. While no wheel clamps, v and ω change linearly over the sample, and
//! the clamp never raises |v ± ωL/2| or |ω|; so their size at the sample's start plus the
//! whole sample's change bounds every substep's (with a margin for rounding). A NaN fails.
template <int L>
CDNC_LANES_INLINE bool calm_sample(const PredictionModel& m, const LaneState<L>& s, lanes::Real<L> accel,
                                   lanes::Real<L> angular_accel) {
  using lanes::abs;
  constexpr double kMargin = 1 - 1e-9;
  const double span = m.substeps * m.h;
  const lanes::Real<L> omega = abs<L>(s.omega) + span * abs<L>(angular_accel);  // ≥ every |ω|
  const lanes::Real<L> turn = m.h / 2 * (omega + m.h / 2 * abs<L>(angular_accel));  // ≥ every |h/2 · ω_mid|
  const lanes::Real<L> wheel = (abs<L>(s.v) + span * abs<L>(accel) + omega * m.half_track) * m.inv_radius;
  return lanes::all<L>((turn <= kPolynomialTurn * kMargin) & (wheel <= m.max_wheel_speed * kMargin));
}

//! B RK4 substeps: first what does not depend on the heading (v, ω, θ and each substep's
//! turn), then the heading's chain of rotations and the position. Substep by substep, the
//! turn's polynomials sat on the chain from one heading to the next; apart, B of them are
//! computed side by side, with the same operations on the same values. `kCalm`: calm_sample
//! holds, so no lane needs the library's turn or the wheel clamp; otherwise both are checked,
//! and B is 1 (a clamp changes the ω the next substep turns by).
template <int L, int B, bool kCalm>
CDNC_LANES_INLINE void substeps(const PredictionModel& m, LaneState<L>& s, lanes::Real<L> accel,
                                lanes::Real<L> angular_accel, const LaneHeading<L>& back) {
  static_assert(kCalm || B == 1, "a checked substep's clamp decides the next one's turn");
  using Real = lanes::Real<L>;
  const double h = m.h;
  Real v_start[B], v_mid[B], v_end[B];
  LaneHeading<L> half3[B], twice[B];
  for (int b = 0; b < B; ++b) {
    v_start[b] = s.v;
    v_mid[b] = s.v + h / 2 * accel;
    v_end[b] = s.v + h * accel;
    const Real omega_mid = s.omega + h / 2 * angular_accel;
    half3[b] = rotation<L, kCalm>(h / 2 * omega_mid);
    twice[b] = doubled<L>(half3[b]);
    s.theta += h * omega_mid;
    s.v = v_end[b];
    s.omega += h * angular_accel;
  }
  for (int b = 0; b < B; ++b) {
    const LaneHeading<L> heading{s.cos, s.sin};
    const LaneHeading<L> r3 = rotate<L>(heading, half3[b]);
    const LaneHeading<L> r2 = rotate<L>(r3, back);
    const LaneHeading<L> r4 = rotate<L>(heading, twice[b]);
    s.x += h / 6 * (v_start[b] * heading.cos + 2 * v_mid[b] * (r2.cos + r3.cos) + v_end[b] * r4.cos);
    s.y += h / 6 * (v_start[b] * heading.sin + 2 * v_mid[b] * (r2.sin + r3.sin) + v_end[b] * r4.sin);
    s.cos = r4.cos;
    s.sin = r4.sin;
  }
  if constexpr (!kCalm) clamp_wheels<L>(m, s);
}

//! The substeps of advance() with every check: the library's turn where a lane's is too wide,
//! and the wheel clamp after each substep.
template <int L>
CDNC_LANES_INLINE void checked_substeps(const PredictionModel& m, LaneState<L>& s, lanes::Real<L> accel,
                                        lanes::Real<L> angular_accel, const LaneHeading<L>& back) {
  for (int j = 0; j < m.substeps; ++j) substeps<L, 1, false>(m, s, accel, angular_accel, back);
}

//! One sample with the torques held, as PredictionModel::advance explains.
template <int L>
CDNC_LANES_INLINE void advance(const PredictionModel& m, LaneState<L>& s, lanes::Real<L> tau_right,
                               lanes::Real<L> tau_left) {
  const double h = m.h;
  const lanes::Real<L> accel = (tau_right + tau_left) * m.accel_per_torque;
  const lanes::Real<L> angular_accel = (tau_right - tau_left) * m.alpha_per_torque;
  // δ3 − δ2 = (h/2)² α whatever ω is, so the second stage's heading is the third's turned back
  // by a rotation fixed for the whole sample: one polynomial a substep instead of two.
  const LaneHeading<L> back = rotation<L>(-(h / 2) * (h / 2) * angular_accel);
  if (calm_sample<L>(m, s, accel, angular_accel)) {
    constexpr int kBlock = 5;  // substeps whose turns are computed side by side
    int j = 0;
    for (; j + kBlock <= m.substeps; j += kBlock) substeps<L, kBlock, true>(m, s, accel, angular_accel, back);
    for (; j < m.substeps; ++j) substeps<L, 1, true>(m, s, accel, angular_accel, back);
  } else {
    checked_substeps<L>(m, s, accel, angular_accel, back);
  }
}

template <int L>
CDNC_LANES_INLINE lanes::Mask<L> is_finite(const LaneState<L>& s) {
  return lanes::is_finite<L>(s.x) & lanes::is_finite<L>(s.y) & lanes::is_finite<L>(s.theta) &
         lanes::is_finite<L>(s.v) & lanes::is_finite<L>(s.omega);
}

}  // namespace cdnc::detail
