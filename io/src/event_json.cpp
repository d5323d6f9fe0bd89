// The events' data (sample, swarm record) written straight into a buffer as dump() would write
// them, without building a JSON tree: a run streams a thousand of them (server/src/jobs).
#include "cdnc/io/json.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>

namespace cdnc::io {

json number_or_null(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

namespace {

//! The sample columns in the order a json object (a std::map) keeps its keys, for each choice
//! of PLANT.md's extra columns.
const std::vector<SampleColumn>& sorted_sample_columns(PlantColumns extra) {
  static const auto sorted = [] {
    std::array<std::vector<SampleColumn>, 4> all;
    for (int i = 0; i < 4; ++i) {
      all[i] = sample_columns({(i & 1) != 0, (i & 2) != 0});
      std::sort(all[i].begin(), all[i].end(),
                [](const SampleColumn& a, const SampleColumn& b) { return a.name < b.name; });
    }
    return all;
  }();
  return sorted[(extra.measured ? 1 : 0) + (extra.applied ? 2 : 0)];
}

//! `"key":`; the keys here are plain identifiers, which JSON writes unescaped.
void append_key(std::string& out, std::string_view key) {
  out += '"';
  out += key;
  out += "\":";
}

void append_integer(std::string& out, long long value) {
  char buffer[24];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

}  // namespace

void append_number(std::string& out, double value) {
  if (!std::isfinite(value)) {
    out += "null";
    return;
  }
  // The formatter dump() itself calls for a double (nlohmann's serializer::dump_float, into a
  // buffer of 64): the same Grisu2 digits and the same layout ("0.0", "1e-05", "1.5e+300").
  // Its namespace is the library's detail: the unit tests compare against dump() so that an
  // upgrade that changed it would show.
  char buffer[64];
  char* end = nlohmann::detail::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, end);
}

void append_sample_json(std::string& out, const Sample& sample, PlantColumns extra) {
  char separator = '{';
  for (const SampleColumn& column : sorted_sample_columns(extra)) {
    out += separator;
    separator = ',';
    append_key(out, column.name);
    append_number(out, sample.*column.member);
  }
  out += '}';
}

void append_swarm_record_json(std::string& out, const SwarmRecord& record, TuningMode mode) {
  // Sorted: best_fitness, best_weights, diversity, iteration, mean_fitness, t, worst_fitness.
  out += '{';
  append_key(out, "best_fitness");
  append_number(out, record.best_fitness);
  out += ',';
  append_key(out, "best_weights");
  char separator = '[';
  for (double w : record.best_weights) {
    out += separator;
    separator = ',';
    append_number(out, w);
  }
  out += separator == '[' ? "[]" : "]";
  out += ',';
  append_key(out, "diversity");
  append_number(out, record.diversity);
  out += ',';
  if (mode == TuningMode::offline) {
    append_key(out, "iteration");
    append_integer(out, record.iteration);
    out += ',';
  }
  append_key(out, "mean_fitness");
  append_number(out, record.mean_fitness);
  out += ',';
  if (mode == TuningMode::online) {
    append_key(out, "t");
    append_number(out, record.t);
    out += ',';
  }
  append_key(out, "worst_fitness");
  append_number(out, record.worst_fitness);
  out += '}';
}

}  // namespace cdnc::io
