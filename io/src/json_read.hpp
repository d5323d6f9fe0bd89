#pragma once
// Reading JSON values with errors that name the field (private to cdnc::io): shared by the
// configuration reader (json.cpp) and the study reader (study_json.cpp).

#include <cmath>
#include <string>

#include "cdnc/config.hpp"
#include "cdnc/io/json.hpp"

namespace cdnc::io::detail {

//! "a number", "an array", … as the messages say it.
inline std::string type_name(const json& value) {
  if (value.is_number()) return "a number";
  if (value.is_boolean()) return "a boolean";
  if (value.is_string()) return "a string";
  if (value.is_array()) return "an array";
  if (value.is_object()) return "an object";
  return "null";
}

[[noreturn]] inline void wrong_type(const std::string& field, const char* expected, const json& value) {
  throw ConfigError(field, field + " must be " + expected + ", got " + type_name(value));
}

//! A finite number, or ConfigError naming `field`.
inline double read_double(const json& value, const std::string& field) {
  if (!value.is_number()) wrong_type(field, "a number", value);
  const double number = value.get<double>();
  if (!std::isfinite(number)) throw ConfigError(field, field + " must be a finite number");
  return number;
}

}  // namespace cdnc::io::detail
