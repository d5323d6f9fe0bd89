#include "cdnc/io/text.hpp"

#include <cstdint>
#include <cstdio>
#include <vector>

#include "cdnc/config.hpp"

namespace cdnc::io {
namespace {

//! Length of the valid UTF-8 sequence starting at text[i], or 0 if none starts there.
std::size_t utf8_sequence_length(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<std::uint8_t>(text[k]); };
  const std::uint8_t b0 = byte(i);
  if (b0 < 0x80) return 1;
  std::size_t length = 0;
  std::uint8_t lo = 0x80, hi = 0xBF;  // the range allowed for the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    length = 2;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    length = 3;
    if (b0 == 0xE0) lo = 0xA0;  // overlong
    if (b0 == 0xED) hi = 0x9F;  // UTF-16 surrogates
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    length = 4;
    if (b0 == 0xF0) lo = 0x90;  // overlong
    if (b0 == 0xF4) hi = 0x8F;  // above U+10FFFF
  } else {
    return 0;  // a continuation byte, C0/C1 (overlong) or F5..FF
  }
  if (i + length > text.size()) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < length; ++k) {
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  }
  return length;
}

//! Where the scanner is: one entry per open array or object.
struct Level {
  bool is_object = false;
  std::string key;             ///< object: the last key read
  std::size_t index = 0;       ///< array: the element being read
  bool expecting_key = false;  ///< object: a string here is a key
};

//! The dotted path of the value being read; an object's last key counts only once its value
//! has begun (not while the next key is expected).
std::string path_of(const std::vector<Level>& levels) {
  std::string path;
  for (const Level& level : levels) {
    if (!level.is_object) {
      path += '[';
      path += std::to_string(level.index);
      path += ']';
    } else if (!level.expecting_key && !level.key.empty()) {
      path += (path.empty() ? "" : ".") + level.key;
    }
  }
  return path;
}

[[noreturn]] void invalid_utf8(std::string_view text, std::size_t offset, const std::string& field,
                               const char* where) {
  char detail[64];
  std::snprintf(detail, sizeof detail, "byte 0x%02X at offset %zu",
                static_cast<unsigned>(static_cast<std::uint8_t>(text[offset])), offset);
  const std::string subject = field.empty() ? std::string("the body") : field;
  throw ConfigError(field, subject + " is not valid UTF-8 (" + where + detail + ")");
}

}  // namespace

std::size_t find_invalid_utf8(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t length = utf8_sequence_length(text, i);
    if (length == 0) return i;
    i += length;
  }
  return std::string_view::npos;
}

std::string to_valid_utf8(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t length = utf8_sequence_length(text, i);
    if (length == 0) {
      out += "\xEF\xBF\xBD";  // U+FFFD
      ++i;
    } else {
      out.append(text.substr(i, length));
      i += length;
    }
  }
  return out;
}

void check_document_text(std::string_view text) {
  // A structural scan that tracks the path only; the parser reports syntax errors later, so
  // malformed input merely gives a rougher path here, never an error of its own.
  std::vector<Level> levels;
  // A raw control character inside a string is malformed JSON: from there on the path is a
  // guess, so errors name no field (and never quote a key holding a NUL).
  bool path_known = true;
  const auto field = [&] { return path_known ? path_of(levels) : std::string(); };
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '"') {
      const bool is_key = !levels.empty() && levels.back().is_object && levels.back().expecting_key;
      std::string value;
      std::size_t j = i + 1;
      for (; j < text.size() && text[j] != '"';) {
        if (text[j] == '\\' && j + 1 < text.size() &&
            static_cast<unsigned char>(text[j + 1]) < 0x80) {  // an escape: two ASCII bytes
          if (is_key) value.append(text.substr(j, 2));
          j += 2;
          continue;
        }
        if (static_cast<unsigned char>(text[j]) < 0x20) path_known = false;
        const std::size_t length = utf8_sequence_length(text, j);
        if (length == 0) invalid_utf8(text, j, field(), is_key ? "in a key, " : "");
        if (is_key) value.append(text.substr(j, length));
        j += length;
      }
      if (is_key) {
        levels.back().key = std::move(value);
        levels.back().expecting_key = false;
      }
      i = j + 1;
      continue;
    }
    const std::size_t length = utf8_sequence_length(text, i);
    if (length == 0) invalid_utf8(text, i, field(), "");
    switch (c) {
      case '{':
      case '[':
        if (static_cast<int>(levels.size()) >= kMaxNestingDepth) {
          const std::string where = field();
          throw ConfigError(where, (where.empty() ? std::string("the document") : where) +
                                       " nests arrays and objects deeper than " +
                                       std::to_string(kMaxNestingDepth) + " levels");
        }
        levels.push_back({c == '{', {}, 0, c == '{'});
        break;
      case '}':
      case ']':
        if (!levels.empty()) levels.pop_back();
        break;
      case ',':
        if (!levels.empty()) {
          if (levels.back().is_object) {
            levels.back().expecting_key = true;
          } else {
            ++levels.back().index;
          }
        }
        break;
      default:
        break;
    }
    i += length;
  }
}

}  // namespace cdnc::io
