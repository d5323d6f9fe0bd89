#pragma once
// The one strict integer parse of the server (ids in paths, query parameters, Last-Event-ID):
//
//  - Only decimal digits are taken: no sign, no blank, no trailing text, nothing empty.
//  - A value that does not fit in 64 bits is refused, not wrapped.
//  - Ids add one rule: they are written without leading zeros and start at 1, so "07" and
//    "0" name nothing (a path has one spelling per job).

#include <charconv>
#include <cstdint>
#include <optional>
#include <string_view>

namespace cdnc::server {

//! The unsigned decimal integer `text` spells, or nullopt.
inline std::optional<std::uint64_t> parse_unsigned(std::string_view text) {
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end) return std::nullopt;
  return value;
}

//! The job id `text` spells (a positive integer without leading zeros), or 0 for none.
inline std::uint64_t parse_id(std::string_view text) {
  if (text.empty() || text.front() == '0') return 0;
  return parse_unsigned(text).value_or(0);
}

}  // namespace cdnc::server
