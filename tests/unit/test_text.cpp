// The checks on a body's raw text: UTF-8 and nesting depth, with the field named.
#include <doctest/doctest.h>

#include "cdnc/io/json.hpp"
#include "cdnc/io/text.hpp"

using namespace cdnc;
using io::json;

namespace {
//! "field | message" of the ConfigError check_document_text throws, or "(accepted)".
std::string checked(std::string_view text) {
  try {
    io::check_document_text(text);
  } catch (const ConfigError& e) {
    return e.field() + " | " + e.what();
  }
  return "(accepted)";
}
}  // namespace

TEST_CASE("valid UTF-8 of every length is accepted, in strings and keys") {
  CHECK(checked(R"({"robot": {"mass": 1}})") == "(accepted)");
  CHECK(checked("{\"k\u00e9y\": \"\u00e9\u20ac\xF0\x9F\x98\x80\"}") == "(accepted)");
  CHECK(checked("\"\xF4\x8F\xBF\xBF\"") == "(accepted)");  // U+10FFFF
  CHECK(io::find_invalid_utf8("plain \xC3\xA9") == std::string_view::npos);
}

TEST_CASE("each kind of ill-formed UTF-8 is found at its offset") {
  CHECK(io::find_invalid_utf8("ab\xFF") == 2);              // never valid
  CHECK(io::find_invalid_utf8("a\x80") == 1);               // lone continuation
  CHECK(io::find_invalid_utf8("\xC0\xAF") == 0);            // overlong '/'
  CHECK(io::find_invalid_utf8("\xE0\x80\xAF") == 0);        // overlong, three bytes
  CHECK(io::find_invalid_utf8("x\xED\xA0\x80") == 1);       // surrogate U+D800
  CHECK(io::find_invalid_utf8("\xF4\x90\x80\x80") == 0);    // above U+10FFFF
  CHECK(io::find_invalid_utf8("ok\xE2\x82") == 2);          // truncated at the end
  CHECK(io::find_invalid_utf8("\xC3\x28") == 0);            // bad continuation
}

TEST_CASE("invalid UTF-8 names the field whose value, key or element holds it") {
  CHECK(checked("{\"trajectory\": {\"kind\": \"circ\xFFle\"}}") ==
        "trajectory.kind | trajectory.kind is not valid UTF-8 (byte 0xFF at offset 29)");
  CHECK(checked("{\"robot\": {\"m\xFE\": 1}}").rfind("robot | robot is not valid UTF-8 (in a key, byte 0xFE", 0) == 0);
  CHECK(checked("{\"pso\": {\"lower\": [1, 2, \"\xC0\"]}}").rfind("pso.lower[2] | ", 0) == 0);
  CHECK(checked("{\"weights\": \xFE}").rfind("weights | ", 0) == 0);      // outside any string
  CHECK(checked("{\"a\": 1, \"\xFF\": 2}").rfind(" | the body is not valid UTF-8 (in a key", 0) == 0);
  CHECK(checked("\xFF").rfind(" | the body is not valid UTF-8", 0) == 0);
}

TEST_CASE("nesting deeper than the limit is refused with the path where it happens") {
  std::string ok(io::kMaxNestingDepth, '[');
  CHECK(checked(ok) == "(accepted)");
  CHECK(checked(ok + "[").find("nests arrays and objects deeper than 64 levels") != std::string::npos);
  const std::string deep = R"({"pso": {"lower": )" + std::string(200, '[');
  CHECK(checked(deep).rfind("pso.lower", 0) == 0);
  // Brackets inside strings are text, not nesting.
  CHECK(checked("[\"" + std::string(500, '[') + "\"]") == "(accepted)");
}

TEST_CASE("parse_document checks the text first, so messages never carry invalid bytes") {
  try {
    io::config_from_json(io::parse_document("{\"robot\": {\"m\xFFss\": 1}}"));
    FAIL("accepted");
  } catch (const ConfigError& e) {
    CHECK(e.field() == "robot");
    CHECK_NOTHROW(json(std::string(e.what())).dump());  // strict: throws on invalid UTF-8
  }
  CHECK_THROWS_WITH_AS(io::parse_document(std::string(100000, '[')),
                       doctest::Contains("deeper than 64"), ConfigError);
}

TEST_CASE("to_valid_utf8 replaces each bad byte with U+FFFD and keeps the rest") {
  CHECK(io::to_valid_utf8("a\xFF" "b") == "a\xEF\xBF\xBD" "b");
  CHECK(io::to_valid_utf8("\xC3\xA9") == "\xC3\xA9");
  CHECK(io::find_invalid_utf8(io::to_valid_utf8("\xED\xA0\x80\xE2\x82")) == std::string_view::npos);
}

TEST_CASE("a raw control character in a key leaves the field unnamed rather than quote a NUL") {
  // Found by the fuzzer: the field began with NUL bytes, so the message's what() was empty.
  const char raw[] = "{\"\0\0tuning\": {\"mode\": \"\xE2\x82\"}}";
  const std::string text(raw, sizeof raw - 1);
  const std::string result = checked(text);
  CHECK(result.rfind(" | the body is not valid UTF-8", 0) == 0);
}

TEST_CASE("a parse error that quotes half of a valid character is made valid UTF-8") {
  // Found by the fuzzer: nlohmann's "last read: '123456789\xD0'" cut the character D0 82.
  try {
    io::parse_document("{\"pso\":{\"seed\":123456789\xD0\x82}");
    FAIL("accepted");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("malformed JSON") == 0);
    CHECK(io::find_invalid_utf8(e.what()) == std::string_view::npos);
  }
}

TEST_CASE("a byte after a backslash is checked too") {
  // Found by the fuzzer: "\\\x9C" in a key skipped the check as if it were an escape.
  CHECK(checked("{\"tuning\": {\"m\\\x9C\": 1}}").rfind("tuning | tuning is not valid UTF-8 (in a key, byte 0x9C", 0) == 0);
  CHECK(checked("{\"a\\\"\\u00e9\": \"\\\\\"}") == "(accepted)");
}
