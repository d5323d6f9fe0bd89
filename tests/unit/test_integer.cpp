// The one integer rule (io/integer.hpp), table-driven: every reader of an integer field calls it,
// so these rows are what pso.seed, a study's seed and trials, a run id in a study … accept.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "cdnc/io/integer.hpp"
#include "cdnc/io/json.hpp"
#include "cdnc/io/study_json.hpp"

using namespace cdnc;

namespace {

struct Row {
  const char* text;            ///< the JSON value as written
  std::int64_t lo, hi;
  bool accepted;
  std::int64_t value;          ///< when accepted
  const char* message;         ///< when refused: the whole message for field "f"
};

constexpr std::int64_t k53 = io::kMaxExactInteger;

const std::vector<Row> kRows = {
    {"3", 0, k53, true, 3, ""},
    {"3.0", 0, k53, true, 3, ""},
    {"3e0", 0, k53, true, 3, ""},
    {"-0.0", 0, k53, true, 0, ""},
    {"-4", -10, 10, true, -4, ""},
    {"9007199254740992", 0, k53, true, k53, ""},
    {"9007199254740991.0", 0, k53, true, k53 - 1, ""},
    {"9007199254740993", 0, k53, false, 0, "f must be an integer in [0, 9007199254740992], got 9007199254740993"},
    {"18446744073709551615", 0, k53, false, 0,
     "f must be an integer in [0, 9007199254740992], got 18446744073709551615"},
    {"9007199254740993.0", 0, k53, false, 0,
     "f must be an integer in [0, 9007199254740992], got the float 9007199254740992: a float "
     "of 2^53 or more is not exact; write it without a decimal point"},
    {"1e300", 0, k53, false, 0,
     "f must be an integer in [0, 9007199254740992], got the float 1e+300: a float of 2^53 "
     "or more is not exact; write it without a decimal point"},
    {"-1", 0, k53, false, 0, "f must be an integer in [0, 9007199254740992], got -1"},
    {"11", 0, 10, false, 0, "f must be an integer in [0, 10], got 11"},
    {"20.0", 0, 10, false, 0, "f must be an integer in [0, 10], got 20"},
    {"2.5", 0, 10, false, 0, "f must be an integer, got 2.5"},
    {"\"3\"", 0, 10, false, 0, "f must be an integer, got a string"},
    {"true", 0, 10, false, 0, "f must be an integer, got a boolean"},
    {"null", 0, 10, false, 0, "f must be an integer, got null"},
    {"[1]", 0, 10, false, 0, "f must be an integer, got an array"},
};

}  // namespace

TEST_CASE("the integer rule, row by row") {
  for (const Row& row : kRows) {
    CAPTURE(row.text);
    const auto value = nlohmann::json::parse(row.text);
    if (row.accepted) {
      CHECK(io::read_integer(value, "f", row.lo, row.hi) == row.value);
      continue;
    }
    try {
      io::read_integer(value, "f", row.lo, row.hi);
      FAIL("accepted");
    } catch (const ConfigError& e) {
      CHECK(e.field() == "f");
      CHECK(std::string(e.what()) == row.message);
    }
  }
}

TEST_CASE("every integer field follows the rule: pso.seed, a study's seed and trials") {
  const auto refused = [](const std::string& text) {
    try {
      io::study_from_json(nlohmann::json::parse(text));
    } catch (const ConfigError& e) {
      return e.field() + ": " + e.what();
    }
    return std::string("accepted");
  };
  const std::string base = R"("base": {"controller": {"kind": "kanayama"}})";
  // The same value, the same answer, whichever field.
  CHECK(refused("{" + base + R"(, "seed": 3.0})") == "accepted");
  CHECK(refused(R"({"base": {"controller": {"kind": "kanayama"}, "pso": {"seed": 3.0}}})") == "accepted");
  CHECK(refused("{" + base + R"(, "seed": 9007199254740993.0})").rfind("seed: seed must be an integer in", 0) == 0);
  CHECK(refused(R"({"base": {"controller": {"kind": "kanayama"}, "pso": {"seed": 9007199254740993.0}}})")
            .rfind("base.pso.seed: base.pso.seed must be an integer in", 0) == 0);
  CHECK(refused("{" + base + R"(, "seed": 18446744073709551615})") ==
        "seed: seed must be an integer in [0, 9007199254740992], got 18446744073709551615");
  CHECK(refused("{" + base + R"(, "trials": 3.0})") == "accepted");
  CHECK(refused("{" + base + R"(, "trials": 0.5})") == "trials: trials must be an integer, got 0.5");
  CHECK(refused("{" + base + R"(, "trials": -5})") == "trials: trials must be between 1 and 100000, got -5");
}
