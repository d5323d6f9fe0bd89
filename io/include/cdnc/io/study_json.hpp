#pragma once
// The JSON side of robustness studies: the study document in, trial lines (JSON Lines) and the
// summary out. Every input error is a cdnc::ConfigError naming the field (`variations[2].field`).

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "cdnc/study/study.hpp"

namespace cdnc::io {

//! {"base": {configuration + "weights"}, "trials", "seed", "variations": [{"field", "uniform" |
//! "normal" | "choice"}], "failure": {metric: limit}, "tune"}, validated. Keys in `extra_keys`
//! (e.g. the server's "run") are left to the caller; `base` may then be absent if
//! `base_optional` (the caller fills study.base and study.weights, then calls validate()).
Study study_from_json(const nlohmann::json& doc, const std::vector<std::string>& extra_keys = {},
                      bool base_optional = false);

//! The study as a document study_from_json reads back to the same study: {"base": {configuration
//! + "weights"}, "trials", "seed", "variations", "failure", "tune"}, every field given. Posting it
//! again gives the same trials, byte for byte.
nlohmann::ordered_json study_to_json(const Study& study);

//! One trial line: {"trial", "values": {field: value}, "outcome", "failed", "metrics"}.
nlohmann::ordered_json trial_to_json(const Study& study, const TrialResult& trial);
//! trial_to_json(...).dump(): the bytes every shard prints for this trial.
std::string trial_line(const Study& study, const TrialResult& trial);
//! [[x, y], …] of a trial's decimated path.
nlohmann::json path_to_json(const std::vector<PathPoint>& path);

//! A trial line read back (for the summary); a bad line is a ConfigError naming `line N`.
TrialRecord trial_record_from_json(const nlohmann::ordered_json& line, std::vector<std::string>& fields,
                                   int line_number);
//! Reads JSON Lines (blank lines skipped) into records and the fields they vary.
std::vector<TrialRecord> trial_records_from_lines(std::string_view text, std::vector<std::string>& fields);

//! {"trials", "failed", "metrics": {name: {count, mean, sd, min, p5, p50, p95, max} | null},
//!  "sensitivity": {field: {metric: spearman ρ | null}}}.
nlohmann::ordered_json summary_to_json(const StudySummary& summary);

}  // namespace cdnc::io
