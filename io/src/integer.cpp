// The integer rule (integer.hpp).
#include "cdnc/io/integer.hpp"

#include <cmath>
#include <cstdio>

#include "cdnc/config.hpp"

namespace cdnc::io {

std::string number_text(const nlohmann::json& value) {
  if (value.is_number_float()) {
    const double number = value.get<double>();
    if (std::isfinite(number) && number == std::floor(number) && std::fabs(number) < 1e17) {
      char text[32];
      std::snprintf(text, sizeof text, "%.0f", number);
      return text;
    }
  }
  return value.dump();
}

std::int64_t read_integer(const nlohmann::json& value, const std::string& field, std::int64_t lo,
                          std::int64_t hi) {
  const auto range = [&] {
    return field + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
           "], got " + number_text(value);
  };
  if (value.is_number_unsigned()) {
    const std::uint64_t u = value.get<std::uint64_t>();
    if (hi < 0 || u > static_cast<std::uint64_t>(hi) || static_cast<std::int64_t>(u) < lo) {
      throw ConfigError(field, range());
    }
    return static_cast<std::int64_t>(u);
  }
  if (value.is_number_integer()) {
    const std::int64_t i = value.get<std::int64_t>();
    if (i < lo || i > hi) throw ConfigError(field, range());
    return i;
  }
  if (!value.is_number_float()) {
    throw ConfigError(field, field + " must be an integer, got " +
                                 (value.is_string() ? "a string" : value.is_boolean() ? "a boolean"
                                  : value.is_null() ? "null" : value.is_array() ? "an array"
                                                                                   : "an object"));
  }
  const double number = value.get<double>();
  if (!std::isfinite(number) || number != std::floor(number)) {
    throw ConfigError(field, field + " must be an integer, got " + value.dump());
  }
  if (std::fabs(number) >= static_cast<double>(kMaxExactInteger)) {
    throw ConfigError(field, field + " must be an integer in [" + std::to_string(lo) + ", " +
                                 std::to_string(hi) + "], got the float " + number_text(value) +
                                 ": a float of 2^53 or more is not exact; write it without a decimal point");
  }
  const auto i = static_cast<std::int64_t>(number);
  if (i < lo || i > hi) throw ConfigError(field, range());
  return i;
}

}  // namespace cdnc::io
