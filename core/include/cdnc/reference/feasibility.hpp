#pragma once
// What a reference asks of the robot that it cannot do (docs/spec/PATHS.md, "Feasibility").
// Warnings are data, never a refusal: the run goes ahead and the caller shows them.

#include <string>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/reference/reference.hpp"

namespace cdnc {

//! One warning: the field it concerns (dotted JSON path) and a sentence for the user.
struct Warning {
  std::string field;
  std::string message;
  bool operator==(const Warning&) const = default;
};

//! The warnings of the reference's first `samples` samples (the run's N: a RunGrid's reference
//! runs on by the online horizon, which is no part of the run; at most reference.size()), empty
//! when none applies, in this order:
//! - `trajectory`: |ω_rr| or |ω_rl| exceeds robot.max_wheel_speed at some sample (the message
//!   names the largest value, its wheel and its time);
//! - `trajectory`: θ_r turns by more than π/2 between two samples (|ω_r|·Ts > π/2; the message
//!   names the largest turn and its time), a path too fine for sample_time.
std::vector<Warning> feasibility_warnings(const Reference& reference, const RobotParams& robot,
                                          double sample_time, int samples);

}  // namespace cdnc
