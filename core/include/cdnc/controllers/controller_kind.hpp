#pragma once
// The controller kinds (docs/spec/BASELINES.md) and what the API and PSO need to know of
// each: its parameter names and units, default values and default search box.

#include <array>
#include <optional>
#include <string_view>
#include <vector>

#include "cdnc/controllers/weights.hpp"

namespace cdnc {

//! mpc is no per-sample law of weights: it solves an optimisation at every sample (cdnc/mpc.hpp),
//! and its weights are those of its objective.
enum class ControllerKind { cdnc, kanayama, ramsete, mpc };

//! Every kind, in the order compare runs them.
inline constexpr std::array<ControllerKind, 4> kControllerKinds = {
    ControllerKind::cdnc, ControllerKind::kanayama, ControllerKind::ramsete, ControllerKind::mpc};

struct ControllerInfo {
  ControllerKind kind;
  std::vector<std::string_view> parameters; ///< names, in weight order
  std::vector<std::string_view> units;      ///< one per parameter
  std::optional<Weights> defaults;          ///< textbook gains (mpc: its measured weights); none for the CDNC
  Weights lower, upper;                     ///< the default PSO box
};

const ControllerInfo& controller_info(ControllerKind kind);

//! Length of the kind's parameter vector: cdnc 17, kanayama 5, ramsete 4, mpc 5.
inline int parameter_count(ControllerKind kind) { return controller_info(kind).lower.size(); }

const char* to_string(ControllerKind kind);

}  // namespace cdnc
