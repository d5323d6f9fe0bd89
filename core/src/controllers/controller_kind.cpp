#include "cdnc/controllers/controller_kind.hpp"

namespace cdnc {

const ControllerInfo& controller_info(ControllerKind kind) {
  // Tables of BASELINES.md ("Controller kinds") and MODEL.md ("Tuning", search box).
  static const ControllerInfo kCdnc{
      ControllerKind::cdnc,
      {"v11", "v12", "v13", "v24", "v25", "v26", "v37", "v38", "v39", "w11", "w12", "w13", "w21",
       "w22", "w23", "M1", "M2"},
      std::vector<std::string_view>(17, "1"),
      std::nullopt,
      // MODEL.md's box is ±3 for all 15 network weights. The output weights w11 … w23 get ±1
      // here (README, "Tuning"): |net| = |Σ o_i w_i| ≤ 3 N·m, the torque limit, since |o_i| < 1;
      // beyond it a weight only saturates the actuator, and the swarm's search is better spent
      // inside. The input weights keep ±3, M1, M2 [0, 0.99].
      {-3, -3, -3, -3, -3, -3, -3, -3, -3, -1, -1, -1, -1, -1, -1, 0, 0},
      {3, 3, 3, 3, 3, 3, 3, 3, 3, 1, 1, 1, 1, 1, 1, 0.99, 0.99}};
  static const ControllerInfo kKanayama{ControllerKind::kanayama,
                                        {"k_x", "k_y", "k_theta", "k_v", "k_omega"},
                                        {"1/s", "1/m²", "1/m", "1/s", "1/s"},
                                        Weights{1, 4, 2, 2.5, 2.5},
                                        {0, 0, 0, 0, 0},
                                        {10, 20, 10, 5, 5}};
  static const ControllerInfo kRamsete{ControllerKind::ramsete,
                                       {"b", "zeta", "k_v", "k_omega"},
                                       {"rad²/m²", "1", "1/s", "1/s"},
                                       Weights{2, 0.7, 2.5, 2.5},
                                       {0, 0, 0, 0},
                                       {10, 1, 5, 5}};
  // BASELINES.md's box; the defaults are MpcParams' (docs/controllers.md, "MPC"), not eq. 21's
  // (1, 1, 1, 1, 0): mpc.hpp's MpcParams{} and this row must agree (test_controller_kind).
  static const ControllerInfo kMpc{ControllerKind::mpc,
                                   {"q_x", "q_y", "q_theta", "q_w", "q_T"},
                                   {"1/m²", "1/m²", "1/rad²", "s²/rad²", "1/m²"},
                                   Weights{40, 20, 0, 1, 0},
                                   {0, 0, 0, 0, 0},
                                   {1000, 1000, 1000, 100, 10000}};
  switch (kind) {
    case ControllerKind::kanayama: return kKanayama;
    case ControllerKind::mpc: return kMpc;
    case ControllerKind::ramsete: return kRamsete;
    case ControllerKind::cdnc: break;
  }
  return kCdnc;
}

const char* to_string(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::cdnc: return "cdnc";
    case ControllerKind::kanayama: return "kanayama";
    case ControllerKind::ramsete: return "ramsete";
    case ControllerKind::mpc: return "mpc";
  }
  return "?";
}

}  // namespace cdnc
