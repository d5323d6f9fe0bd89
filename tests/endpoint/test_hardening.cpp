// No 5xx for any body, header or path: invalid UTF-8, limits of the request line and header
// block, half-sent requests, and thousands of mutated bodies. Also the harness's own check for
// sanitizer reports.
#include <doctest/doctest.h>
#include <unistd.h>

#include <map>
#include <random>
#include <thread>

#include "server_process.hpp"

using namespace endpoint;

namespace {

//! The body parsed strictly (nlohmann rejects invalid UTF-8), or null.
json strict_json(const std::string& body) {
  try {
    return json::parse(body);
  } catch (const json::exception&) {
    return nullptr;
  }
}

//! A 4xx error document: {"error": string, "field": string or null}.
bool is_error_document(const json& doc) {
  return doc.is_object() && doc.contains("error") && doc["error"].is_string() &&
         doc.contains("field") && (doc["field"].is_string() || doc["field"].is_null());
}

//! Status and body of one raw exchange (the server closes after the answers here).
std::pair<int, std::string> raw_request(int port, const std::string& request) {
  const int fd = connect_raw(port);
  REQUIRE(fd >= 0);
  send_all(fd, request);
  const std::string response = read_until_close(fd, 10s);
  ::close(fd);
  int status = 0;
  if (response.rfind("HTTP/1.1 ", 0) == 0) status = std::atoi(response.c_str() + 9);
  const auto body = response.find("\r\n\r\n");
  return {status, body == std::string::npos ? std::string() : response.substr(body + 4)};
}

}  // namespace

TEST_CASE("invalid UTF-8 in a body is a 400 naming the field, in a valid JSON document") {
  ServerProcess server;
  auto client = server.client();
  struct Case {
    std::string path, body, field;
  };
  const std::vector<Case> cases = {
      {"/api/runs", "{\"robot\": {\"m\xFFss\": 1}}", "robot"},  // unknown key: the 500 of issue 7
      {"/api/runs", "{\"trajectory\": {\"kind\": \"circ\xC3\x28le\"}}", "trajectory.kind"},
      {"/api/simulate", "{\"weights\": [1, \"\xED\xA0\x80\"]}", "weights[1]"},
      {"/api/simulate", "{\"torques\": \xFE}", "torques"},
      {"/api/runs", "\xEF\xBB\xBF\xFF{}", ""},
  };
  for (const Case& c : cases) {
    CAPTURE(c.body);
    auto result = client->Post(c.path, c.body, "application/json");
    REQUIRE(result);
    CHECK(result->status == 400);
    const json doc = strict_json(result->body);
    REQUIRE_MESSAGE(is_error_document(doc), result->body);
    CHECK(doc["error"].get<std::string>().find("not valid UTF-8") != std::string::npos);
    if (c.field.empty()) {
      CHECK(doc["field"].is_null());
    } else {
      CHECK(doc["field"] == c.field);
    }
  }
  // Nesting beyond the limit is refused before anything recursive sees it.
  auto deep = client->Post("/api/runs", std::string(500000, '['), "application/json");
  REQUIRE(deep);
  CHECK(deep->status == 400);
  CHECK(is_error_document(strict_json(deep->body)));
}

TEST_CASE("paths and headers that are not UTF-8 get valid JSON error documents") {
  ServerProcess server;
  auto client = server.client();
  auto path = client->Get("/api/%FF%FE/x");
  REQUIRE(path);
  CHECK(path->status == 404);
  CHECK(is_error_document(strict_json(path->body)));

  const std::string id = start_run(*client, offline_small());
  wait_for_status(*client, id, {"done"});
  auto header = client->Get("/api/runs/" + id + "/events", {{"Last-Event-ID", "\xFF\xFE"}});
  REQUIRE(header);
  CHECK(header->status == 400);
  const json doc = strict_json(header->body);
  REQUIRE(is_error_document(doc));
  CHECK(doc["field"] == "Last-Event-ID");
  auto query = client->Get("/api/runs/" + id + "/events?last_event_id=%C0%AF");
  REQUIRE(query);
  CHECK(query->status == 400);
  CHECK(is_error_document(strict_json(query->body)));
}

TEST_CASE("a URI over 8 KiB is 414 and a header block over 32 KiB is 431, as JSON") {
  ServerProcess server;
  const std::string long_path = "/api/health?pad=" + std::string(9000, 'a');
  auto [uri_status, uri_body] = raw_request(server.port(), "GET " + long_path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  CHECK(uri_status == 414);
  CHECK(is_error_document(strict_json(uri_body)));

  std::string headers;
  for (int i = 0; i < 40; ++i) headers += "X-Pad-" + std::to_string(i) + ": " + std::string(1000, 'b') + "\r\n";
  auto [block_status, block_body] = raw_request(server.port(), "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\n" + headers + "\r\n");
  CHECK(block_status == 431);
  CHECK(is_error_document(strict_json(block_body)));

  // One header line beyond httplib's own 8 KiB line limit (which answered a bare 400) fits
  // the block: it is served.
  auto [line_status, line_body] = raw_request(
      server.port(), "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\nX-Big: " +
                         std::string(7000, 'c') + "\r\n\r\n");
  CHECK(line_status == 200);

  // Limits just below the caps are served.
  auto [ok_status, ok_body] = raw_request(
      server.port(), "GET /api/runs?label=" + std::string(8000, 'a') + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  CHECK(ok_status == 200);
  CHECK(strict_json(ok_body)["runs"].empty());
  // The server is still healthy.
  CHECK(server.client()->Get("/api/health")->status == 200);
}

TEST_CASE("a half-sent request is answered 408 and closed after the read timeout") {
  ServerProcess server({"--read-timeout", "1"});
  const int fd = connect_raw(server.port());
  REQUIRE(fd >= 0);
  const auto start = Clock::now();
  send_all(fd, "POST /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Le");
  bool closed = false;
  const std::string response = read_until_close(fd, 5s, &closed);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  ::close(fd);
  CHECK(closed);
  CHECK(response.rfind("HTTP/1.1 408 ", 0) == 0);
  CHECK(seconds >= 0.9);
  CHECK_TIMING(seconds < 3.0, "closed after " << seconds << " s (read timeout 1 s)");

  // An idle connection (nothing sent) is closed without an answer.
  const int idle = connect_raw(server.port());
  REQUIRE(idle >= 0);
  const std::string nothing = read_until_close(idle, 5s, &closed);
  ::close(idle);
  CHECK(closed);
  CHECK(nothing.empty());
}

namespace {

//! Posts `total` mutated bodies (every eighth of each kind of mutation) through `client`; every
//! answer must be a 2xx or a 4xx error document, never a 500.
void post_mutated_bodies(ServerProcess& server, httplib::Client& client, int total) {
  const std::uint32_t seed = 20261213;
  CAPTURE(seed);
  std::mt19937 rng(seed);
  auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };

  const json weights = json::array({0.5, 0.1, 0.2, 0.3, 0.1, 0.2, 1, 0.2, 0.3, 1.5, 0.5, 1, 1.5, -0.5, -1, 0.3, 0.3});
  const std::vector<json> bases = {
      {{"trajectory", {{"duration", 0.8}}}, {"weights", weights}},
      {{"trajectory", {{"duration", 0.8}, {"kind", "circle"}}}, {"torques", {{0.1, 0.1}, {0.2, -0.2}}}},
      offline_small(),
      online_small(),
  };
  const std::vector<std::string> invalid_utf8 = {"\xFF", "\xC0\xAF", "\xED\xA0\x80", "\xF4\x90\x80\x80", "\xE2\x82", "\x80", "\xC3\x28"};
  const std::vector<std::string> huge_numbers = {"1e999", "-1e400", "123456789012345678901234567890", "1e308", "-0", "4.9e-324", "18446744073709551616", "9007199254740993"};
  const std::vector<json> wrong_types = {json("text"), json(true), json(nullptr), json::array(), json::object(), json::array({1, "a"}), json(-1), json(1e300)};
  std::map<std::string, int> by_class;
  std::map<int, int> by_status;

  auto mutate = [&](std::string text, const std::string& kind) -> std::string {
    if (kind == "utf8") {
      const std::size_t at = pick(text.size() + 1);
      return text.insert(at, invalid_utf8[pick(invalid_utf8.size())]);
    }
    if (kind == "nesting") {
      const std::size_t depth = 1 + pick(3000);
      return std::string(depth, pick(2) ? '[' : '{') + text;
    }
    if (kind == "nesting-value") {
      const std::size_t depth = 50 + pick(100);
      json doc = json::parse(text);
      std::string inner = std::string(depth, '[') + "1" + std::string(depth, ']');
      doc.erase("trajectory");
      std::string out = doc.dump();
      return out.insert(1, "\"trajectory\": " + inner + (doc.empty() ? "" : ","));
    }
    if (kind == "random") {
      std::string noise(1 + pick(300), '\0');
      for (char& c : noise) c = static_cast<char>(rng() & 0xFF);
      return pick(2) ? noise : text.insert(pick(text.size() + 1), noise);
    }
    if (kind == "truncate") return text.substr(0, pick(text.size() + 1));
    json doc = json::parse(text);
    // A random path into the document.
    json* node = &doc;
    std::string key;
    for (int depth = 0; depth < 3 && (node->is_object() || node->is_array()) && !node->empty(); ++depth) {
      if (node->is_object()) {
        auto it = node->begin();
        std::advance(it, static_cast<long>(pick(node->size())));
        key = it.key();
        if (!(it->is_object() || it->is_array()) || pick(3) == 0) break;
        node = &*it;
      } else {
        const std::size_t i = pick(node->size());
        if (!((*node)[i].is_object() || (*node)[i].is_array()) || pick(3) == 0) break;
        node = &(*node)[i];
      }
    }
    if (kind == "unknown-key") {
      const std::string name = pick(2) ? "bogus_" + std::to_string(pick(100)) : "m\u00e4ss\u20ac";
      if (node->is_object()) (*node)[name] = 1; else doc[name] = "x";
      return doc.dump();
    }
    if (kind == "wrong-type") {
      if (node->is_object() && !key.empty() && node->contains(key)) (*node)[key] = wrong_types[pick(wrong_types.size())];
      else if (node->is_array() && !node->empty()) (*node)[pick(node->size())] = wrong_types[pick(wrong_types.size())];
      else doc = wrong_types[pick(wrong_types.size())];
      return doc.dump();
    }
    // huge numbers: replace a number's text by one that no double or integer holds.
    std::string out = doc.dump();
    std::vector<std::size_t> starts;
    for (std::size_t i = 1; i < out.size(); ++i) {
      if ((std::isdigit(static_cast<unsigned char>(out[i])) || out[i] == '-') && (out[i - 1] == ':' || out[i - 1] == '[' || out[i - 1] == ',')) starts.push_back(i);
    }
    if (starts.empty()) return out + "1e999";
    const std::size_t at = starts[pick(starts.size())];
    std::size_t end = at;
    while (end < out.size() && std::string("0123456789+-.eE").find(out[end]) != std::string::npos) ++end;
    return out.replace(at, end - at, huge_numbers[pick(huge_numbers.size())]);
  };

  const std::vector<std::string> kinds = {"utf8", "nesting", "nesting-value", "random", "truncate", "unknown-key", "wrong-type", "huge-number"};
  int failures = 0;
  for (int i = 0; i < total; ++i) {
    const std::string kind = kinds[static_cast<std::size_t>(i) % kinds.size()];
    const std::string path = (static_cast<std::size_t>(i) / kinds.size()) % 2 ? "/api/runs" : "/api/simulate";
    const std::string body = mutate(bases[pick(bases.size())].dump(), kind);
    auto result = client.Post(path, body, "application/json");
    ++by_class[kind];
    if (!result) {
      ++failures;
      FAIL_CHECK("no answer to " << path << " (" << kind << "): " << httplib::to_string(result.error()));
      continue;
    }
    ++by_status[result->status];
    const json doc = strict_json(result->body);
    const bool ok = (result->status >= 200 && result->status < 300 && doc.is_object()) ||
                    (result->status >= 400 && result->status < 500 && is_error_document(doc));
    if (!ok && ++failures <= 10) {
      FAIL_CHECK(path << " (" << kind << ") answered " << result->status << " " << result->body.substr(0, 300)
                      << "\n  to the body (hex-escaped where not ASCII): " << json(body).dump(-1, ' ', true, json::error_handler_t::replace).substr(0, 400));
    }
    if (result->status == 201 && doc.contains("id")) client.Delete("/api/runs/" + doc["id"].get<std::string>());
  }
  CHECK(failures == 0);
  CHECK(by_status.count(500) == 0);
  for (const auto& [kind, count] : by_class) CHECK(count >= total / static_cast<int>(kinds.size()));
  std::string summary;
  for (const auto& [status, count] : by_status) summary += " " + std::to_string(status) + "×" + std::to_string(count);
  MESSAGE(total << " mutated bodies, statuses:" << summary);
  CHECK(server.client()->Get("/api/health")->status == 200);
}

}  // namespace

TEST_CASE("5000 mutated bodies to /api/simulate and /api/runs: each answer a 2xx or a 4xx error document") {
  ServerProcess server({"--max-queued", "10000", "--max-runs", "1", "--max-finished", "8"});
  auto client = server.client(20s);
  post_mutated_bodies(server, *client, sanitized_build() ? 5000 : 6000);
}

TEST_CASE("mutated bodies with a token configured: the token's requests as without one, the others a 401 document") {
  const std::string token = "fuzz-token-0123456789abcdef0123456789";
  ServerProcess server({"--max-queued", "10000", "--max-runs", "1", "--max-finished", "8", "--token", token});
  auto client = server.client(20s);
  client->set_bearer_token_auth(token.c_str());
  post_mutated_bodies(server, *client, 2000);
  // Without the token every mutated body is refused before it is read, with a JSON 401.
  auto anonymous = server.client(20s);
  for (const std::string& body : {std::string("{\"robot\": {\"mass\": \"\xFF\"}}"), std::string(5000, '['),
                                  std::string("{}")}) {
    auto result = anonymous->Post("/api/runs", body, "application/json");
    REQUIRE(result);
    CHECK(result->status == 401);
    CHECK(is_error_document(strict_json(result->body)));
  }
}

TEST_CASE("the harness recognises sanitizer reports in a server log") {
  CHECK(find_sanitizer_report("[info] listening\n[info] stopped\n").empty());
  CHECK_FALSE(find_sanitizer_report("==12==ERROR: AddressSanitizer: heap-use-after-free on address").empty());
  CHECK_FALSE(find_sanitizer_report("WARNING: ThreadSanitizer: data race (pid=7)\n  Write of size 8").empty());
  CHECK_FALSE(find_sanitizer_report("routes.cpp:12:5: runtime error: signed integer overflow").empty());
  CHECK_FALSE(find_sanitizer_report("==9==ERROR: LeakSanitizer: detected memory leaks").empty());
  CHECK(find_sanitizer_report("a\nb\n==1==ERROR: AddressSanitizer: x\nstack").rfind("==1==ERROR", 0) == 0);
}
