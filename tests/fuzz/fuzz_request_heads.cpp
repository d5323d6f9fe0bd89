// Fuzz target: a request head as the connection front receives it, checked by the server's
// framing rule (head_framing_problem, server/src/http/head_waiter.cpp) before httplib parses it.
//
// The input is the bytes a client sends; the head is what the HeadWaiter hands on: up to and
// including the first blank line (CRLF CRLF), or the whole input with one appended. A head the
// rule lets through must be unambiguous to every reader on the way (a proxy in front, httplib
// behind), which this file checks with a reading of its own, written from RFC 9112 rather than
// from the rule: CRLF line ends only, no control byte but HTAB, no folded line, a colon after a
// name without whitespace on every header line, and for the body at most one framing: one
// Content-Length of 1 to 18 digits, or one Transfer-Encoding that is exactly `chunked`. A head
// let through that breaks any of these is a request that could be smuggled: the run aborts.
#include <algorithm>
#include <cctype>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "http/connection_server.hpp"

namespace {

[[noreturn]] void smuggled(std::string_view head, const char* why) {
  std::fprintf(stderr, "head let through although %s: \"", why);
  for (unsigned char c : head) {
    if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') {
      std::fputc(c, stderr);
    } else {
      std::fprintf(stderr, "\\x%02x", c);
    }
  }
  std::fprintf(stderr, "\"\n");
  std::abort();
}

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

//! The value without the optional whitespace (SP, HTAB) around it.
std::string_view without_ows(std::string_view value) {
  while (!value.empty() && (value.front() == ' ' || value.front() == '\t')) value.remove_prefix(1);
  while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.remove_suffix(1);
  return value;
}

//! Checks an accepted head against the reading described at the top.
void check_unambiguous(std::string_view head) {
  // Lines: every LF must close a CRLF, every CR must open one.
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  for (std::size_t i = 0; i < head.size(); ++i) {
    const auto c = static_cast<unsigned char>(head[i]);
    if (c == '\n') {
      if (i == 0 || head[i - 1] != '\r') smuggled(head, "it has a bare LF");
      lines.push_back(head.substr(start, i - 1 - start));
      start = i + 1;
    } else if (c == '\r') {
      if (i + 1 == head.size() || head[i + 1] != '\n') smuggled(head, "it has a bare CR");
    } else if ((c < 0x20 && c != '\t') || c == 0x7f) {
      smuggled(head, "it has a control byte");
    }
  }
  std::size_t lengths = 0, encodings = 0;
  // lines[0] is the request line; the head ends at the first empty line.
  for (std::size_t n = 1; n < lines.size() && !lines[n].empty(); ++n) {
    const std::string_view line = lines[n];
    if (line.front() == ' ' || line.front() == '\t') smuggled(head, "it has a folded line");
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos || colon == 0) smuggled(head, "a header line has no name and colon");
    const std::string_view name = line.substr(0, colon);
    if (name.find_first_of(" \t") != std::string_view::npos) smuggled(head, "a header name has whitespace");
    const std::string value = lower(without_ows(line.substr(colon + 1)));
    if (lower(name) == "content-length") {
      ++lengths;
      if (value.empty() || value.size() > 18 ||
          !std::all_of(value.begin(), value.end(), [](unsigned char c) { return std::isdigit(c) != 0; })) {
        smuggled(head, "a Content-Length is not 1 to 18 digits");
      }
    } else if (lower(name) == "transfer-encoding") {
      ++encodings;
      if (value != "chunked") smuggled(head, "a Transfer-Encoding is not exactly chunked");
    }
  }
  if (lengths > 1) smuggled(head, "it has two Content-Lengths");
  if (encodings > 1) smuggled(head, "it has two Transfer-Encodings");
  if (lengths == 1 && encodings == 1) smuggled(head, "it has both Content-Length and Transfer-Encoding");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view sent(reinterpret_cast<const char*>(data), size);
  const std::size_t blank = sent.find("\r\n\r\n");
  const std::string head = blank == std::string_view::npos ? std::string(sent) + "\r\n\r\n"
                                                            : std::string(sent.substr(0, blank + 4));
  if (cdnc::server::head_framing_problem(head).empty()) check_unambiguous(head);
  return 0;
}
