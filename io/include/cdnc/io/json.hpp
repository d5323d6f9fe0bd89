#pragma once
// The JSON adapter shared by the `cdnc` CLI and `cdnc-server`: configuration in (partial
// documents merge over the defaults, unknown fields are errors), results out.
// Every input error is a cdnc::ConfigError whose field() is the dotted JSON path.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/simulation.hpp"
#include "cdnc/tuning.hpp"

namespace cdnc::io {

using nlohmann::json;

//! Parses text; malformed JSON is a ConfigError with an empty field. Rejects a non-object.
json parse_document(std::string_view text);

//! The configuration fields of `doc` merged over the defaults, then validated. Top-level keys
//! listed in `extra_keys` are left for the caller; any other unknown key is an error.
Config config_from_json(const json& doc, const std::vector<std::string>& extra_keys = {});

//! Every configuration field, filled in.
json config_to_json(const Config& config);

//! A configuration plus either `weights` (17 numbers) or `torques` ([[τ_r, τ_l], …]).
struct SimulateRequest {
  Config config;
  std::optional<Weights> weights;
  std::optional<std::vector<Torques>> torques;
};

SimulateRequest simulate_request_from_json(const json& doc,
                                           const std::vector<std::string>& extra_keys = {});

//! Runs a simulate request (closed or open loop).
SimulationResult run(const SimulateRequest& request);

//! One sample as an object of the 17 columns.
json sample_to_json(const Sample& sample);
//! Samples as columns: {"t": [...], "x": [...], ...}.
json samples_to_json(const std::vector<Sample>& samples);
//! {"iteration": [...], "best_mse": [...]}.
json iterations_to_json(const std::vector<IterationRecord>& iterations);

//! `cdnc simulate` output: {"samples", "mse", "outcome"}.
json result_to_json(const SimulationResult& result);
//! `cdnc tune` output: {"samples", "iterations", "weights", "mse", "outcome"}.
json result_to_json(const TuningResult& result);

//! A header row of the 17 column names, then one row per sample.
std::string samples_to_csv(const std::vector<Sample>& samples);

//! A finite double as JSON; NaN or infinity as null.
json number_or_null(double value);

}  // namespace cdnc::io
