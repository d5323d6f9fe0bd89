// Fuzz target: a request body on its way to a configuration, as cdnc-server reads it
// (cdnc::io::parse_document, then the document's reader and validation).
//
// The first byte picks the document, the rest is the body:
//   '0' (and every even byte)  POST /api/runs      configuration (+ realtime_factor)
//   '1'                        POST /api/simulate  configuration + weights or torques
//   '2'                        POST /api/studies   a study document (issue 11)
// (the first byte modulo 3). Further documents get a case of their own in kDocuments.
//
// Any input error must be a cdnc::ConfigError whose message and field the server can put in a
// JSON error document as they are: both are dumped strictly here, so bytes that are not UTF-8
// (the 500s of issue 7) abort the run. Anything else thrown, or any sanitizer report, is a crash.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>
#include <string_view>

#include "cdnc/io/json.hpp"
#include "cdnc/io/study_json.hpp"

namespace {

using cdnc::io::json;

//! The body as the server's routes take it: a blank body is the empty object.
json parse_body(std::string_view body) {
  if (body.find_first_not_of(" \t\r\n") == std::string_view::npos) return json::object();
  return cdnc::io::parse_document(body);
}

void read_run(const json& doc) {
  const cdnc::Config config = cdnc::io::config_from_json(doc, {"realtime_factor"});
  cdnc::validate_for_tuning(config);
}

void read_simulate(const json& doc) { (void)cdnc::io::simulate_request_from_json(doc); }

void read_study(const json& doc) { (void)cdnc::io::study_from_json(doc, {"run"}, /*base_optional=*/true); }

using Reader = void (*)(const json&);
constexpr Reader kDocuments[] = {read_run, read_simulate, read_study};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const Reader read = kDocuments[data[0] % (sizeof kDocuments / sizeof kDocuments[0])];
  const std::string_view body(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    read(parse_body(body));
  } catch (const cdnc::ConfigError& e) {
    // What the server sends back; json::dump throws type_error 316 on bytes that are not UTF-8.
    const std::string document = json{{"error", e.what()}, {"field", e.field()}}.dump();
    if (std::string_view(e.what()).empty()) {
      std::fprintf(stderr, "a ConfigError without a message (field \"%s\")\n", e.field().c_str());
      std::abort();
    }
    (void)document;
  }
  return 0;
}
