#pragma once
// MODEL.md's finite differences from sampled positions p_k to the reference columns, with
// PATHS.md's rule for a step of zero length (a waypoint path resting past its end, or at its
// start). make_reference's second half for any kind: for paper, circle and figure_eight no step
// is that short, so their columns are the same bits as before.

#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/reference/reference.hpp"

namespace cdnc {

//! A reference step at most this long keeps the previous heading (PATHS.md, "Past the end") [m].
inline constexpr double kZeroStepLength = 1e-12;

//! Headings θ_r(k) = atan2(p_{k+1} − p_k) for k = 0 … size−2, unwrapped along k so each step is
//! at most π (MODEL.md). Where |p_{k+1} − p_k| ≤ kZeroStepLength, θ_r(k) = θ_r(k−1); the steps
//! before the first longer one take that one's heading (0 if no step is longer).
std::vector<double> step_headings(const std::vector<double>& x, const std::vector<double>& y);

//! MODEL.md's headings without the zero-step rule: atan2 of every forward difference, unwrapped
//! (the built-in kinds never rest, and keep the bits they always had).
std::vector<double> unwrapped_headings(const std::vector<double>& x, const std::vector<double>& y);

//! The reference columns from positions and their headings (θ_r(0) … θ_r(samples) at least).
Reference reference_from_headings(const std::vector<double>& x, const std::vector<double>& y,
                                  const std::vector<double>& heading, const RobotParams& robot,
                                  double sample_time, int samples);

//! The reference for `samples` samples from positions p_0 … p_{samples+1} (two past the end:
//! θ_r(k) needs p_{k+1} and ω_r(k) needs θ_r(k+1)), headings by step_headings. Throws
//! std::invalid_argument on fewer.
Reference reference_from_positions(const std::vector<double>& x, const std::vector<double>& y,
                                   const RobotParams& robot, double sample_time, int samples);

}  // namespace cdnc
