#pragma once
// Checks on a request body's raw text before it is parsed: it must be UTF-8 (JSON's encoding)
// and nest no deeper than a configuration ever needs. Both failures are ConfigErrors that name
// the field holding the offending byte or bracket, so that no message built from the input can
// carry bytes that are not UTF-8.

#include <cstddef>
#include <string>
#include <string_view>

namespace cdnc::io {

//! Arrays and objects nested deeper than this are refused (a configuration needs 3).
inline constexpr int kMaxNestingDepth = 64;

//! Throws ConfigError when `text` holds a byte sequence that is not UTF-8 (RFC 3629: no
//! overlong forms, no surrogates, nothing above U+10FFFF) or nests arrays and objects deeper
//! than kMaxNestingDepth. The error's field is the dotted path of the value, key or element
//! where that happens ("trajectory.kind", "pso.lower[3]"), empty when it is outside any.
void check_document_text(std::string_view text);

//! Offset of the first byte that does not start or continue a valid UTF-8 sequence, or npos.
std::size_t find_invalid_utf8(std::string_view text);

//! `text` with each invalid UTF-8 sequence replaced by U+FFFD, for echoing input safely.
std::string to_valid_utf8(std::string_view text);

}  // namespace cdnc::io
