#include "server_process.hpp"

#include <doctest/doctest.h>
#include <fcntl.h>
#include <signal.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#ifndef CDNC_SERVER_BIN
#error "CDNC_SERVER_BIN must name the cdnc-server executable"
#endif

extern char** environ;

namespace endpoint {

namespace fs = std::filesystem;

namespace {

// A client that vanishes must not kill the test process either.
const bool sigpipe_ignored = [] {
  signal(SIGPIPE, SIG_IGN);
  return true;
}();

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

}  // namespace

ServerProcess::ServerProcess(const std::vector<std::string>& args) {
  (void)sigpipe_ignored;
  char pattern[] = "/tmp/cdnc-endpoint-XXXXXX";
  REQUIRE(mkdtemp(pattern) != nullptr);
  dir_ = pattern;
  const fs::path web = fs::path(dir_) / "web";
  fs::create_directories(web / "js");
  write_file(web / "index.html", "<!doctype html><title>endpoint test page</title>\n");
  write_file(web / "js" / "app.js", "export const answer = 42;\n");
  write_file(fs::path(dir_) / "secret.txt", "TOP SECRET\n");
  log_path_ = dir_ + "/server.log";

  // CDNC_TEST_SERVER_BIN runs the tests against another build's binary (to check that a test
  // fails on the code it was written to catch).
  const char* other_bin = std::getenv("CDNC_TEST_SERVER_BIN");
  std::vector<std::string> argv_strings = {other_bin && *other_bin ? other_bin : CDNC_SERVER_BIN, "--host", "127.0.0.1", "--port", "0",
                                           "--web-root", web.string(), "--keep-alive", "0.2",
                                           "--data-dir", ""};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : argv_strings) argv.push_back(s.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  const int spawned = posix_spawn(&pid_, argv_strings.front().c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  REQUIRE_MESSAGE(spawned == 0, "cannot start " << argv_strings.front());

  // The server logs "listening on http://127.0.0.1:<port>" once bound.
  const std::regex listening(R"(listening on http://127\.0\.0\.1:(\d+))");
  const auto deadline = Clock::now() + 10s;
  while (Clock::now() < deadline) {
    std::smatch match;
    const std::string text = log();
    if (std::regex_search(text, match, listening)) {
      port_ = std::stoi(match[1]);
      break;
    }
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      exit_status_ = status;
      break;
    }
    std::this_thread::sleep_for(5ms);
  }
  REQUIRE_MESSAGE(port_ > 0, "cdnc-server did not start; its log:\n" << log());
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0) {
    // SIGTERM first, so that a sanitizer's exit-time checks (LeakSanitizer) run and report.
    kill(pid_, SIGTERM);
    const auto deadline = Clock::now() + 5s;
    bool exited = false;
    while (!exited && Clock::now() < deadline) {
      exited = waitpid(pid_, &exit_status_, WNOHANG) == pid_;
      if (!exited) std::this_thread::sleep_for(2ms);
    }
    if (!exited) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &exit_status_, 0);
    }
    pid_ = -1;
  }
  check_sanitizer_report();
  std::error_code ec;
  fs::remove_all(dir_, ec);
}

long ServerProcess::rss_kib() const {
  if (pid_ <= 0) return 0;
  std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return 0;
}

void ServerProcess::check_sanitizer_report() const {
  if (checked_) return;
  checked_ = true;
  const std::string report = find_sanitizer_report(log());
  CHECK_MESSAGE(report.empty(), "cdnc-server reported:\n" << report);
  if (exit_status_ != -1 && WIFEXITED(exit_status_)) {
    static const std::array<int, 6> kSanitizerExitCodes = {86, 87, 88, 89, 23, 66};
    const int code = WEXITSTATUS(exit_status_);
    CHECK_MESSAGE(std::find(kSanitizerExitCodes.begin(), kSanitizerExitCodes.end(), code) ==
                      kSanitizerExitCodes.end(),
                  "cdnc-server exited with status " << code << ", a sanitizer's; its log:\n"
                                                    << log());
  }
}

std::string find_sanitizer_report(const std::string& log) {
  static const std::array<const char*, 6> kMarkers = {
      "ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "WARNING: ThreadSanitizer",
      "ThreadSanitizer: ", "runtime error: ", "SUMMARY: UndefinedBehaviorSanitizer"};
  for (const char* marker : kMarkers) {
    const auto at = log.find(marker);
    if (at == std::string::npos) continue;
    const auto start = log.rfind('\n', at);
    return log.substr(start == std::string::npos ? 0 : start + 1, 4000);
  }
  return {};
}

bool sanitized_build() {
#if defined(CDNC_SANITIZED) || defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  return true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
  return true;
#else
  return false;
#endif
#else
  return false;
#endif
}

bool timing_asserted() { return !sanitized_build(); }

double latency_budget_ms() { return 250.0; }

long raise_open_file_limit() {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) != 0) return -1;
  limit.rlim_cur = limit.rlim_max;
  setrlimit(RLIMIT_NOFILE, &limit);
  getrlimit(RLIMIT_NOFILE, &limit);
  return static_cast<long>(limit.rlim_cur);
}

int connect_raw(int port, int receive_buffer) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  if (receive_buffer > 0) {
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
  }
  const int on = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

bool send_all(int fd, const std::string& data) {
  std::size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return false;
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

std::string read_until_close(int fd, std::chrono::milliseconds timeout, bool* closed) {
  std::string text;
  if (closed) *closed = false;
  const auto deadline = Clock::now() + timeout;
  char buffer[65536];
  while (Clock::now() < deadline) {
    pollfd pfd{fd, POLLIN, 0};
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (::poll(&pfd, 1, static_cast<int>(std::max<long long>(1, left.count()))) <= 0) continue;
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) {
      if (closed) *closed = true;
      break;
    }
    text.append(buffer, static_cast<std::size_t>(n));
  }
  return text;
}

std::vector<double> request_latencies(int port, const std::string& path, int count) {
  std::vector<double> latencies;
  for (int i = 0; i < count; ++i) {
    httplib::Client client("127.0.0.1", port);
    client.set_connection_timeout(5s);
    client.set_read_timeout(5s);
    const auto start = Clock::now();
    auto result = client.Get(path);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    if (!result || result->status != 200) continue;
    latencies.push_back(ms);
  }
  return latencies;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return INFINITY;
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

std::unique_ptr<httplib::Client> ServerProcess::client(std::chrono::milliseconds read_timeout) const {
  auto client = std::make_unique<httplib::Client>("127.0.0.1", port_);
  client->set_read_timeout(read_timeout);
  client->set_connection_timeout(2s);
  return client;
}

std::optional<std::chrono::milliseconds> ServerProcess::stop(int signal,
                                                             std::chrono::milliseconds timeout) {
  if (pid_ <= 0) return std::nullopt;
  const auto start = Clock::now();
  kill(pid_, signal);
  while (Clock::now() - start < timeout) {
    if (waitpid(pid_, &exit_status_, WNOHANG) == pid_) {
      pid_ = -1;
      check_sanitizer_report();
      return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - start);
    }
    std::this_thread::sleep_for(1ms);
  }
  kill(pid_, SIGKILL);
  waitpid(pid_, &exit_status_, 0);
  pid_ = -1;
  check_sanitizer_report();
  return std::nullopt;
}

std::string ServerProcess::log() const {
  std::ifstream in(log_path_);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

namespace {

//! Parses one SSE block (the text between blank lines).
void parse_block(const std::string& block, SseStream& stream) {
  SseEvent event;
  bool has_field = false;
  std::istringstream lines(block);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty()) continue;
    if (line[0] == ':') {
      if (line.find("keep-alive") != std::string::npos) ++stream.keep_alive_comments;
      continue;
    }
    has_field = true;
    if (line.rfind("id: ", 0) == 0) {
      event.id = std::stoull(line.substr(4));
    } else if (line.rfind("event: ", 0) == 0) {
      event.event = line.substr(7);
    } else if (line.rfind("data: ", 0) == 0) {
      event.raw = line.substr(6);
      event.data = json::parse(event.raw, nullptr, false);
      if (event.data.is_discarded()) stream.malformed = true;
    } else if (line.rfind("retry: ", 0) != 0) {
      stream.malformed = true;
    }
  }
  if (!has_field) return;
  if (event.id == 0 || event.event.empty()) stream.malformed = true;
  event.received = Clock::now();
  if (event.event == "done") stream.saw_done = true;
  stream.events.push_back(std::move(event));
}

}  // namespace

SseStream read_events(int port, const std::string& run_id, const httplib::Headers& headers,
                      std::size_t stop_after, const std::string& query) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(10s);
  client.set_connection_timeout(2s);
  SseStream stream;
  std::string buffer;
  auto result = client.Get(
      "/api/runs/" + run_id + "/events" + query, headers,
      [&](const httplib::Response& response) {
        stream.status = response.status;
        stream.content_type = response.get_header_value("Content-Type");
        return true;
      },
      [&](const char* data, std::size_t length) {
        buffer.append(data, length);
        const std::size_t before = stream.events.size();
        for (std::size_t end; stream.events.size() < stop_after &&
                              (end = buffer.find("\n\n")) != std::string::npos;) {
          parse_block(buffer.substr(0, end + 1), stream);
          stream.text.append(buffer, 0, end + 2);
          buffer.erase(0, end + 2);
        }
        if (stream.events.size() > before) ++stream.deliveries;
        return stream.events.size() < stop_after;
      });
  if (result && stream.status == 0) stream.status = result->status;
  return stream;
}

json body_json(const httplib::Result& result) {
  if (!result) return nullptr;
  json doc = json::parse(result->body, nullptr, false);
  return doc.is_discarded() ? json(nullptr) : doc;
}

std::string start_run(httplib::Client& client, const json& body) {
  auto result = client.Post("/api/runs", body.dump(), "application/json");
  REQUIRE(result);
  REQUIRE_MESSAGE(result->status == 201, result->body);
  const json doc = body_json(result);
  REQUIRE(doc.contains("id"));
  CHECK(result->get_header_value("Location") == "/api/runs/" + doc["id"].get<std::string>());
  return doc["id"].get<std::string>();
}

std::string wait_for_status(httplib::Client& client, const std::string& id,
                            const std::set<std::string>& wanted,
                            std::chrono::milliseconds timeout) {
  std::string status;
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    const json doc = body_json(client.Get("/api/runs/" + id));
    if (doc.is_object() && doc.contains("status")) {
      status = doc["status"].get<std::string>();
      if (wanted.count(status)) return status;
    }
    std::this_thread::sleep_for(5ms);
  }
  return status;
}

json offline_small() {
  return {{"trajectory", {{"duration", 2.0}}},
          {"sample_time", 0.1},
          {"substeps", 2},
          {"pso", {{"particles", 4}, {"iterations", 3}}},
          {"tuning", {{"mode", "offline"}}}};
}

json online_small() {
  return {{"trajectory", {{"duration", 1.0}}},
          {"sample_time", 0.1},
          {"substeps", 2},
          {"pso", {{"particles", 3}, {"iterations", 2}}},
          {"tuning", {{"mode", "online"}, {"horizon", 3}}}};
}

json long_paced() {
  return {{"trajectory", {{"duration", 60.0}}},
          {"sample_time", 0.1},
          {"substeps", 2},
          {"pso", {{"particles", 2}, {"iterations", 1}}},
          {"tuning", {{"mode", "online"}, {"horizon", 2}}},
          {"realtime_factor", 1.0}};
}

json long_busy() {
  return {{"tuning", {{"mode", "offline"}}}, {"pso", {{"particles", 100}, {"iterations", 3000}}}};
}

}  // namespace endpoint
