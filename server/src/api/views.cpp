// How the API writes a run and a study (views.hpp): their list entries and detail documents.
#include "api/views.hpp"

#include "cdnc/io/json.hpp"
#include "cdnc/io/study_json.hpp"
#include "timestamp.hpp"

namespace cdnc::server {

namespace {

using io::json;

json optional_number(const std::optional<double>& value) {
  return value ? io::number_or_null(*value) : json(nullptr);
}

json optional_metrics(const std::optional<Metrics>& metrics) {
  return metrics ? io::metrics_to_json(*metrics) : json(nullptr);
}

json optional_group(const Run& run) {
  return run.group() ? json(*run.group()) : json(nullptr);
}

json optional_label(const Run& run) { return run.label().empty() ? json(nullptr) : json(run.label()); }

}  // namespace

json run_summary(const Run& run) {
  if (const RunRecord* stored = run.stored()) return json::parse(stored->summary);
  const RunSnapshot s = run.snapshot();
  return {{"id", s.id},
          {"status", to_string(s.status)},
          {"progress", s.progress},
          {"mse", optional_number(s.mse)},
          {"created", timestamp_or_null(s.created)},
          {"kind", to_string(run.kind())},
          {"group", optional_group(run)},
          {"label", optional_label(run)},
          {"metrics", optional_metrics(s.metrics)}};
}

json run_detail(const Run& run) {
  if (const RunRecord* stored = run.stored()) return json::parse(stored->detail);
  const RunSnapshot s = run.snapshot();
  json doc{{"id", s.id},
           {"status", to_string(s.status)},
           {"progress", s.progress},
           {"config", io::config_to_json(run.config())},
           {"realtime_factor", run.realtime_factor()},
           {"mse", optional_number(s.mse)},
           {"weights", nullptr},
           {"kind", to_string(run.kind())},
           {"group", optional_group(run)},
           {"label", optional_label(run)},
           {"metrics", optional_metrics(s.metrics)},
           {"outcome", s.outcome ? json(to_string(*s.outcome)) : json(nullptr)},
           {"created", timestamp_or_null(s.created)},
           {"started", timestamp_or_null(s.started)},
           {"finished", timestamp_or_null(s.finished)},
           {"warnings", io::warnings_to_json(s.warnings)}};
  if (s.weights) doc["weights"] = io::weights_to_json(*s.weights);
  if (!s.error.empty()) doc["error"] = s.error;
  return doc;
}

json study_entry(const StudyJob& job, const StudySnapshot& s) {
  const int trials = job.study().trials;
  return {{"id", s.id},
          {"status", to_string(s.status)},
          {"progress", static_cast<double>(s.completed) / trials},
          {"trials", trials},
          {"completed", s.completed},
          {"failed", s.failed},
          {"run", job.source_run() ? json(*job.source_run()) : json(nullptr)},
          {"created", timestamp_or_null(s.created)}};
}

json study_detail(const StudyJob& job, const StudySnapshot& s) {
  json doc = study_entry(job, s);
  const Study& study = job.study();
  json fields = json::array();
  for (const Variation& v : study.variations) fields.push_back(to_string(v.field));
  json failure = json::object();
  for (const FailureLimit& f : study.failure) failure[std::string(kMetricNames[f.metric])] = f.limit;
  doc["kind"] = to_string(study.base.controller.kind);
  doc["seed"] = study.seed;
  doc["tune"] = study.tune;
  doc["fields"] = std::move(fields);
  doc["failure"] = std::move(failure);
  doc["base"] = io::config_to_json(study.base);
  doc["warnings"] = io::warnings_to_json(job.base_warnings());
  doc["weights"] = io::weights_to_json(study.weights);
  // The document the study was made from, every field given: posted again, the same trials.
  doc["request"] = json::parse(io::study_to_json(study).dump());
  doc["started"] = timestamp_or_null(s.started);
  doc["finished"] = timestamp_or_null(s.finished);
  doc["error"] = s.error.empty() ? json(nullptr) : json(s.error);
  doc["summary"] = s.summary ? json::parse(s.summary->dump()) : json(nullptr);
  return doc;
}

}  // namespace cdnc::server
