#pragma once
// The JSON side of optimiser comparisons (`cdnc optimizers`, POST /api/optimizers): one line a
// run (JSON Lines, what a shard prints) and the summary.

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "cdnc/tuning/optimizer_study.hpp"

namespace cdnc::io {

//! {"optimizer", "seed", "outcome", "mse", "rms_position", "evaluations", "seconds",
//!  "curve": {"evaluations": [...], "value": [...]}}; non-finite figures are null.
nlohmann::ordered_json optimizer_run_to_json(const OptimizerRun& run);
//! A run line read back; a bad one is a ConfigError naming `line N`.
OptimizerRun optimizer_run_from_json(const nlohmann::ordered_json& line, int line_number);
//! Reads JSON Lines (blank lines skipped).
std::vector<OptimizerRun> optimizer_runs_from_lines(std::string_view text);

//! {"grid": [evaluations], "optimizers": [{"optimizer", "runs", "diverged", "mse": {q1, median,
//!  q3}, "rms_position", "evaluations", "evaluations_per_second", "final_mse": [ascending],
//!  "curve": {"q1": [...], "median": [...], "q3": [...]}}]}.
nlohmann::ordered_json optimizer_summary_to_json(const OptimizerStudySummary& summary);

//! "pso,cmaes" → the kinds, in order; a bad name is a ConfigError naming `field`.
std::vector<OptimizerKind> optimizers_from_list(const std::string& list, const std::string& field);
//! "1-15", "3", "1,4,9-12" → the seeds (1 … 2^53), at most 10,000; a bad list is a ConfigError
//! naming `field`.
std::vector<std::uint64_t> seeds_from_list(const std::string& list, const std::string& field);

}  // namespace cdnc::io
