#pragma once
// How the API writes a run and a study (private to cdnc_server):
//
//  - Each document is built here only, from one consistent snapshot, for the routes that serve
//    it and for the store that keeps it (RunViews, StudyViews), so both hold the same bytes.
//  - A job read back from the store is served as stored: its documents are not rebuilt.

#include <nlohmann/json.hpp>

#include "jobs/run_manager.hpp"
#include "jobs/study_manager.hpp"

namespace cdnc::server {

//! GET /api/runs entry and GET /api/runs/{id} of a run (as stored for a run from the store).
nlohmann::json run_summary(const Run& run);
nlohmann::json run_detail(const Run& run);

//! GET /api/studies entry and GET /api/studies/{id} of a study, from snapshot `s`.
nlohmann::json study_entry(const StudyJob& job, const StudySnapshot& s);
nlohmann::json study_detail(const StudyJob& job, const StudySnapshot& s);

}  // namespace cdnc::server
