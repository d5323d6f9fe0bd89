#include "cdnc/io/optimizers_json.hpp"

#include <cmath>
#include <sstream>

#include "cdnc/io/json.hpp"

namespace cdnc::io {
namespace {

using ojson = nlohmann::ordered_json;
constexpr double kInf = std::numeric_limits<double>::infinity();

ojson figure(double value) { return std::isfinite(value) ? ojson(value) : ojson(nullptr); }

ojson quartiles_to_json(const Quartiles& q) {
  return {{"q1", figure(q.q1)}, {"median", figure(q.median)}, {"q3", figure(q.q3)}};
}

[[noreturn]] void bad_line(int line_number, const std::string& what) {
  throw ConfigError("line " + std::to_string(line_number), "line " + std::to_string(line_number) + ": " + what);
}

OptimizerKind optimizer_named(const std::string& name, const std::string& field) {
  for (OptimizerKind kind : {OptimizerKind::pso, OptimizerKind::cmaes, OptimizerKind::xnes, OptimizerKind::sade}) {
    if (name == to_string(kind)) return kind;
  }
  throw ConfigError(field, field + " must name optimisers among \"pso\", \"cmaes\", \"xnes\", \"sade\", got \"" +
                               name + "\"");
}

}  // namespace

ojson optimizer_run_to_json(const OptimizerRun& run) {
  ojson values = ojson::array();
  for (double v : run.curve_value) values.push_back(figure(v));
  return {{"optimizer", to_string(run.optimizer)},
          {"seed", run.seed},
          {"outcome", to_string(run.outcome)},
          {"mse", figure(run.mse)},
          {"rms_position", run.rms_position ? figure(*run.rms_position) : ojson(nullptr)},
          {"evaluations", run.evaluations},
          {"seconds", run.seconds},
          {"curve", {{"evaluations", run.curve_evaluations}, {"value", std::move(values)}}}};
}

OptimizerRun optimizer_run_from_json(const ojson& line, int line_number) {
  OptimizerRun run;
  try {
    if (!line.is_object()) bad_line(line_number, "a run line must be an object");
    run.optimizer = optimizer_named(line.at("optimizer").get<std::string>(), "line " + std::to_string(line_number));
    run.seed = line.at("seed").get<std::uint64_t>();
    const std::string outcome = line.at("outcome").get<std::string>();
    run.outcome = outcome == "completed" ? Outcome::completed
                  : outcome == "cancelled" ? Outcome::cancelled
                                           : Outcome::diverged;
    run.mse = line.at("mse").is_null() ? kInf : line.at("mse").get<double>();
    if (!line.at("rms_position").is_null()) run.rms_position = line.at("rms_position").get<double>();
    run.evaluations = line.at("evaluations").get<std::uint64_t>();
    run.seconds = line.at("seconds").get<double>();
    run.curve_evaluations = line.at("curve").at("evaluations").get<std::vector<std::uint64_t>>();
    for (const auto& v : line.at("curve").at("value")) run.curve_value.push_back(v.is_null() ? kInf : v.get<double>());
    if (run.curve_value.size() != run.curve_evaluations.size()) {
      bad_line(line_number, "curve.evaluations and curve.value must have the same length");
    }
  } catch (const nlohmann::json::exception& e) {
    bad_line(line_number, std::string("not a run line (") + e.what() + ")");
  }
  return run;
}

std::vector<OptimizerRun> optimizer_runs_from_lines(std::string_view text) {
  std::vector<OptimizerRun> runs;
  std::istringstream in{std::string(text)};
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    ojson doc;
    try {
      doc = ojson::parse(line);
    } catch (const nlohmann::json::exception&) {
      bad_line(number, "malformed JSON");
    }
    runs.push_back(optimizer_run_from_json(doc, number));
  }
  return runs;
}

ojson optimizer_summary_to_json(const OptimizerStudySummary& summary) {
  ojson list = ojson::array();
  for (const OptimizerSummary& s : summary.optimizers) {
    ojson q1 = ojson::array(), median = ojson::array(), q3 = ojson::array(), ecdf = ojson::array();
    for (const Quartiles& q : s.curve) {
      q1.push_back(figure(q.q1));
      median.push_back(figure(q.median));
      q3.push_back(figure(q.q3));
    }
    for (double v : s.final_mse) ecdf.push_back(figure(v));
    list.push_back({{"optimizer", to_string(s.optimizer)},
                    {"runs", s.runs},
                    {"diverged", s.diverged},
                    {"mse", quartiles_to_json(s.mse)},
                    {"rms_position", quartiles_to_json(s.rms_position)},
                    {"evaluations", quartiles_to_json(s.evaluations)},
                    {"evaluations_per_second", quartiles_to_json(s.evaluations_per_second)},
                    {"final_mse", std::move(ecdf)},
                    {"curve", {{"q1", std::move(q1)}, {"median", std::move(median)}, {"q3", std::move(q3)}}}});
  }
  ojson grid = ojson::array();
  for (double g : summary.grid) grid.push_back(g);
  return {{"grid", std::move(grid)}, {"optimizers", std::move(list)}};
}

std::vector<OptimizerKind> optimizers_from_list(const std::string& list, const std::string& field) {
  std::vector<OptimizerKind> kinds;
  std::stringstream in(list);
  for (std::string name; std::getline(in, name, ',');) {
    const OptimizerKind kind = optimizer_named(name, field);
    if (std::find(kinds.begin(), kinds.end(), kind) != kinds.end()) {
      throw ConfigError(field, field + " names \"" + name + "\" twice");
    }
    kinds.push_back(kind);
  }
  if (kinds.empty()) throw ConfigError(field, field + " must name at least one optimiser, got \"" + list + "\"");
  return kinds;
}

std::vector<std::uint64_t> seeds_from_list(const std::string& list, const std::string& field) {
  constexpr std::uint64_t kMaxSeed = 9007199254740992ull;  // 2^53, as pso.seed
  constexpr std::size_t kMaxSeeds = 10000;
  std::vector<std::uint64_t> seeds;
  auto number = [&](const std::string& text) {
    std::size_t used = 0;
    unsigned long long v = 0;
    try {
      v = std::stoull(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != text.size() || text[0] == '-' || v > kMaxSeed) {
      throw ConfigError(field, field + " must be seeds or ranges like 1-15 or 1,4,9-12 (0 … 2^53), got \"" + list + "\"");
    }
    return static_cast<std::uint64_t>(v);
  };
  std::stringstream in(list);
  for (std::string part; std::getline(in, part, ',');) {
    const auto dash = part.find('-');
    const std::uint64_t first = number(dash == std::string::npos ? part : part.substr(0, dash));
    const std::uint64_t last = dash == std::string::npos ? first : number(part.substr(dash + 1));
    if (last < first || last - first >= kMaxSeeds || seeds.size() + (last - first + 1) > kMaxSeeds) {
      throw ConfigError(field, field + " must hold 1 to " + std::to_string(kMaxSeeds) + " seeds in rising ranges, got \"" +
                                   list + "\"");
    }
    for (std::uint64_t s = first; s <= last; ++s) seeds.push_back(s);
  }
  if (seeds.empty()) throw ConfigError(field, field + " must name at least one seed, got \"" + list + "\"");
  return seeds;
}

}  // namespace cdnc::io
