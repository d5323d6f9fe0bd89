#pragma once
// The one integer rule of every integer field a JSON document gives (seeds, trials, counts,
// iterations, horizon, run ids …), in the configuration, a study or a request:
//
//  - A JSON integer (3) or an integral float (3.0, 3e0). Anything else is refused: a fraction,
//    a string, a boolean, null.
//  - Exact: an integer literal is compared as written (2^53 + 1 is not 2^53). A float is exact
//    only below 2^53 (above, neighbouring integers share one double: 9007199254740993.0 reads
//    as …992), so a float of magnitude 2^53 or more is refused; write it as an integer.
//  - In [lo, hi], which are at most 2^53 in magnitude: a JavaScript client reads every value
//    back exactly (kMaxExactInteger).
//  - Messages name the field and print the value as an integer (9007199254740992, not
//    9.007199254740992e+15).

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace cdnc::io {

//! 2^53: the largest integer below which every integer is a double (JavaScript's Number).
inline constexpr std::int64_t kMaxExactInteger = std::int64_t{1} << 53;

//! The integer `value` gives by the rule above, or a ConfigError naming `field`.
std::int64_t read_integer(const nlohmann::json& value, const std::string& field, std::int64_t lo,
                          std::int64_t hi);

//! A JSON number as a message prints it: integers (also integral floats) in plain digits,
//! others as dump() writes them; a non-number as dump() writes it.
std::string number_text(const nlohmann::json& value);

}  // namespace cdnc::io
