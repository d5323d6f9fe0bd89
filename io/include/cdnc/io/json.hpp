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
#include "cdnc/plant/simulation.hpp"
#include "cdnc/tuning/tuning.hpp"

namespace cdnc::io {

using nlohmann::json;

//! Parses text; malformed JSON is a ConfigError with an empty field. Rejects a non-object.
json parse_document(std::string_view text);

//! The configuration fields of `doc` merged over the defaults, then validated. Top-level keys
//! listed in `extra_keys` are left for the caller; any other unknown key is an error.
Config config_from_json(const json& doc, const std::vector<std::string>& extra_keys = {});

//! Every configuration field, filled in.
json config_to_json(const Config& config);

//! The trajectory object of a configuration: the kind's own fields only (a waypoint path's
//! `times` is null when left out), so that it reads back as the same trajectory.
json trajectory_to_json(const TrajectoryParams& trajectory);

//! "paper", "circle", "figure_eight" or "waypoints"; ConfigError naming `field` otherwise.
TrajectoryKind trajectory_kind_from_string(const std::string& name, const std::string& field);

//! [{"field", "message"}, ...]: feasibility warnings, [] when none applies.
json warnings_to_json(const std::vector<Warning>& warnings);

//! The reference's first `samples` samples as columns t, x_ref, y_ref, theta_ref, v_ref,
//! omega_ref, wheel_right_ref, wheel_left_ref.
json reference_to_json(const Reference& reference, double sample_time, int samples);

//! A configuration's reference without a run (POST /api/paths/preview, cdnc path --preview):
//! {"samples": reference_to_json, "duration", "sample_time", "warnings"}.
json path_preview_to_json(const Config& config);

//! A configuration plus either `weights` (the kind's parameter count of numbers) or `torques`
//! ([[τ_r, τ_l], …]), run by the core's simulate(SimulationRequest). For a baseline kind with
//! neither, the kind's default gains.
using SimulateRequest = SimulationRequest;

SimulateRequest simulate_request_from_json(const json& doc,
                                           const std::vector<std::string>& extra_keys = {});

//! One sample as an object of the 17 columns.
json sample_to_json(const Sample& sample, PlantColumns extra = {});
//! Samples as columns: {"t": [...], "x": [...], ...}.
json samples_to_json(const std::vector<Sample>& samples, PlantColumns extra = {});
//! {"iteration": [...], "best_mse": [...]}.
json iterations_to_json(const std::vector<IterationRecord>& iterations);
//! One swarm record: {"t" (online) or "iteration" (offline), "best_fitness", "mean_fitness",
//! "worst_fitness", "diversity", "best_weights"}; +∞ and NaN become null.
json swarm_record_to_json(const SwarmRecord& record, TuningMode mode);
//! The same keys, columnar: each holds an array with one entry per record (best_weights an
//! array of arrays).
json swarm_to_json(const std::vector<SwarmRecord>& records, TuningMode mode);

//! An array of numbers (non-finite as null).
json weights_to_json(const Weights& weights);
//! The scorecard: {"mse", "rms_position", …, "wheel_limited"} (settled figures null if none).
json metrics_to_json(const Metrics& metrics);

//! [[x, y], …] of predicted positions.
json path_to_json(const std::vector<PlanPoint>& path);
//! One sample's MPC plan: {"t", "objective", "iterations", "torques": [[τ_r, τ_l] × H],
//! "path": [[x, y] × H]} (BASELINES.md, `mpc`).
json plan_to_json(const MpcPlan& plan);
//! {"samples", "mse", "metrics", "outcome"}, and "plans" (one per sample) for kind mpc.
json result_to_json(const SimulationResult& result);
//! `cdnc simulate` output: the above and "weights", those it ran with (null for torques).
json result_to_json(const SimulateRequest& request, const SimulationResult& result);
//! `cdnc tune` output: {"kind", "samples", "iterations", "weights", "mse", "metrics", "outcome"},
//! and "plans" for kind mpc, "predictions" (per sample, [[x, y] × H]) for online tuning.
json result_to_json(const TuningResult& result);

//! The configurations of a comparison, one per kind in kControllerKinds order, each with its
//! kind's default box, each validated for a comparison (validate_for_comparison). `weights`, `pso.lower`, `pso.upper` and
//! `controller.kind` belong to one kind: any of them is a ConfigError naming it.
std::vector<Config> compare_configs_from_json(const json& doc, const std::vector<std::string>& extra_keys = {});
//! One entry of `cdnc compare`: {"kind", "weights", "mse", "metrics", "outcome"}.
json compare_entry_to_json(const TuningResult& result);

//! GET /api/controllers: {"controllers": [{"kind", "parameters", "units", "defaults", "lower", "upper"}…]}.
json controllers_to_json();
//! A kind by name; an unknown name is a ConfigError for `field` listing the kinds.
ControllerKind kind_from_string(const std::string& name, const std::string& field);

//! A header row of the 17 column names, then one row per sample.
std::string samples_to_csv(const std::vector<Sample>& samples, PlantColumns extra = {});

//! A finite double as JSON; NaN or infinity as null.
json number_or_null(double value);

// The texts of the server's per-sample events, written straight into `out` without a JSON tree
// (they go out hundreds of times a run, on the tuning thread). Each appends exactly the bytes
// that dump() of the function named writes: keys in the same (sorted) order, numbers through
// the JSON library's own shortest-round-trip formatter, non-finite as null.

//! number_or_null(value).dump()
void append_number(std::string& out, double value);
//! sample_to_json(sample, extra).dump()
void append_sample_json(std::string& out, const Sample& sample, PlantColumns extra = {});
//! swarm_record_to_json(record, mode).dump()
void append_swarm_record_json(std::string& out, const SwarmRecord& record, TuningMode mode);

}  // namespace cdnc::io
