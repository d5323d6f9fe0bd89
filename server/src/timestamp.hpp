#pragma once
// Times in the API's documents: ISO 8601 UTC with milliseconds ("2026-12-13T18:23:47.120Z").

#include <chrono>
#include <string>

#include <nlohmann/json.hpp>

namespace cdnc::server {

std::string iso8601_utc(std::chrono::system_clock::time_point time);

//! iso8601_utc(time), or null for a time that has not come yet (the epoch: not started, …).
nlohmann::json timestamp_or_null(std::chrono::system_clock::time_point time);

}  // namespace cdnc::server
