// A program, not a test: cdnc-server holding N live event streams (docs/benchmarks.md, "Event
// streams"). Each round starts the server (or uses --url), starts a paced run, opens N streams of
// it from one epoll thread that reads everything they send, and measures, once every stream has
// had a sample event: /api/health's latency (p50 / p99 over --requests requests, each on a new
// connection), the server's RSS per stream (VmRSS with the streams minus before) and its thread
// count (/proc/PID/status), and whether stream N+1 gets 503 past --max-streams N. --cpu-jobs K
// runs K busy processes beside it. The figures of each round, then their medians.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <signal.h>
#include <spawn.h>
#include <sys/epoll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

struct Options {
  std::string server = "build/server/cdnc-server";
  std::string url;  // http://127.0.0.1:PORT of a running server (then --pid for its figures)
  int pid = 0;
  int streams = 1000;
  int rounds = 3;
  int requests = 300;
  int cpu_jobs = 0;
  double rate = 1.0;  // the paced run's realtime factor: 10 samples a second at 1
};

void usage(FILE* out) {
  std::fprintf(out,
               "usage: cdnc_streams_bench [options]\n"
               "  --server PATH     cdnc-server to start each round (default build/server/cdnc-server),\n"
               "                    on a free loopback port with --max-streams N and a memory store\n"
               "  --url URL         use the server at http://127.0.0.1:PORT instead (its --max-streams\n"
               "                    must be --streams for the 503 check)\n"
               "  --pid PID         the --url server's process, for its RSS and threads\n"
               "  --streams N       live event streams to hold (default 1000)\n"
               "  --rounds R        rounds; medians are printed after them (default 3)\n"
               "  --requests K      /api/health requests a round, each on a new connection (default 300)\n"
               "  --cpu-jobs J      busy processes beside the server, one a core it may use (default 0)\n"
               "  --rate F          the streamed run's realtime factor: 10 F sample events a second\n"
               "                    to every stream (default 1)\n");
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", flag.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (flag == "--help" || flag == "-h") {
      usage(stdout);
      std::exit(0);
    } else if (flag == "--server") {
      o.server = value();
    } else if (flag == "--url") {
      o.url = value();
    } else if (flag == "--pid") {
      o.pid = std::stoi(value());
    } else if (flag == "--streams") {
      o.streams = std::stoi(value());
    } else if (flag == "--rounds") {
      o.rounds = std::stoi(value());
    } else if (flag == "--requests") {
      o.requests = std::stoi(value());
    } else if (flag == "--cpu-jobs") {
      o.cpu_jobs = std::stoi(value());
    } else if (flag == "--rate") {
      o.rate = std::stod(value());
    } else {
      std::fprintf(stderr, "unknown flag %s\n", flag.c_str());
      usage(stderr);
      std::exit(2);
    }
  }
  return o;
}

int connect_to(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  const int on = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
  return fd;
}

bool send_all(int fd, const std::string& text) {
  for (std::size_t sent = 0; sent < text.size();) {
    const ssize_t n = ::send(fd, text.data() + sent, text.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return false;
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

//! One request on a new connection, read until the peer closes (Connection: close); its text.
std::string request(int port, const std::string& method, const std::string& path, const std::string& body = {}) {
  const int fd = connect_to(port);
  if (fd < 0) return {};
  timeval timeout{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  std::string text = method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n";
  if (!body.empty() || method == "POST") {
    text += "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n";
  }
  text += "\r\n" + body;
  std::string answer;
  if (send_all(fd, text)) {
    char buffer[8192];
    for (ssize_t n; (n = ::recv(fd, buffer, sizeof buffer, 0)) > 0;) answer.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return answer;
}

//! /api/health on a new connection: milliseconds to its whole answer, or NAN.
double health_ms(int port) {
  const auto start = Clock::now();
  const std::string answer = request(port, "GET", "/api/health");
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  return answer.rfind("HTTP/1.1 200", 0) == 0 ? ms : NAN;
}

long status_field(int pid, const char* name) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  const std::string prefix = std::string(name) + ":";
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) == 0) return std::stol(line.substr(prefix.size()));
  }
  return -1;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

double median(std::vector<double> values) { return percentile(std::move(values), 50); }

//! A started cdnc-server, stopped (SIGTERM) by the destructor.
struct Server {
  pid_t pid = -1;
  int port = 0;
  std::string log_path;
  Server(const std::string& binary, int max_streams) {
    char dir[] = "/tmp/cdnc-streams-bench-XXXXXX";
    if (!::mkdtemp(dir)) return;
    log_path = std::string(dir) + "/server.log";
    std::vector<std::string> args = {binary, "--host", "127.0.0.1", "--port", "0", "--data-dir", "",
                                     "--max-streams", std::to_string(max_streams)};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    if (posix_spawn(&pid, binary.c_str(), &actions, nullptr, argv.data(), environ) != 0) pid = -1;
    posix_spawn_file_actions_destroy(&actions);
    const std::regex listening(R"(listening on http://127\.0\.0\.1:(\d+))");
    for (auto deadline = Clock::now() + 10s; pid > 0 && Clock::now() < deadline; std::this_thread::sleep_for(10ms)) {
      std::ifstream in(log_path);
      std::stringstream text;
      text << in.rdbuf();
      std::smatch match;
      const std::string s = text.str();
      if (std::regex_search(s, match, listening)) {
        port = std::stoi(match[1]);
        break;
      }
    }
  }
  ~Server() {
    if (pid <= 0) return;
    ::kill(pid, SIGTERM);
    int status = 0;
    const auto deadline = Clock::now() + 10s;
    while (::waitpid(pid, &status, WNOHANG) != pid) {
      if (Clock::now() > deadline) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        break;
      }
      std::this_thread::sleep_for(5ms);
    }
    std::remove(log_path.c_str());
    ::rmdir(log_path.substr(0, log_path.rfind('/')).c_str());
  }
};

//! Busy processes (what `yes >/dev/null` would be), killed by the destructor.
struct CpuJobs {
  std::vector<pid_t> pids;
  explicit CpuJobs(int count) {
    for (int i = 0; i < count; ++i) {
      const pid_t pid = ::fork();
      if (pid == 0) {
        volatile unsigned long x = 0;
        for (;;) x = x + 1;
      }
      if (pid > 0) pids.push_back(pid);
    }
  }
  ~CpuJobs() {
    for (pid_t pid : pids) ::kill(pid, SIGKILL);
    for (pid_t pid : pids) ::waitpid(pid, nullptr, 0);
  }
};

//! Reads every stream on one epoll thread; notes which got a 200 head and a sample event.
class Readers {
 public:
  explicit Readers(const std::vector<int>& fds) : fds_(fds), seen_(fds.size(), 0) {
    epoll_ = ::epoll_create1(EPOLL_CLOEXEC);
    for (std::size_t i = 0; i < fds.size(); ++i) {
      epoll_event event{};
      event.events = EPOLLIN;
      event.data.u64 = i;
      ::epoll_ctl(epoll_, EPOLL_CTL_ADD, fds[i], &event);
    }
    thread_ = std::thread([this] { run(); });
  }
  ~Readers() {
    stop_ = true;
    thread_.join();
    ::close(epoll_);
  }
  std::size_t live() const { return live_.load(); }
  std::size_t closed() const { return closed_.load(); }

 private:
  void run() {
    std::vector<epoll_event> events(1024);
    std::vector<std::string> head(fds_.size());
    char buffer[65536];
    while (!stop_) {
      const int n = ::epoll_wait(epoll_, events.data(), static_cast<int>(events.size()), 50);
      for (int k = 0; k < n; ++k) {
        const std::size_t i = events[static_cast<std::size_t>(k)].data.u64;
        const ssize_t got = ::recv(fds_[i], buffer, sizeof buffer, MSG_DONTWAIT);
        if (got <= 0) {
          if (got == 0 || (errno != EAGAIN && errno != EINTR)) {
            ::epoll_ctl(epoll_, EPOLL_CTL_DEL, fds_[i], nullptr);
            ++closed_;
          }
          continue;
        }
        if (seen_[i] == 2) continue;
        // Keep the first bytes only: enough to see the head and a first sample event.
        if (head[i].size() < 16384) head[i].append(buffer, static_cast<std::size_t>(got));
        if (head[i].rfind("HTTP/1.1 200", 0) == 0 && head[i].find("event: sample") != std::string::npos) {
          seen_[i] = 2;
          std::string().swap(head[i]);
          ++live_;
        }
      }
    }
  }
  std::vector<int> fds_;
  std::vector<char> seen_;
  int epoll_ = -1;
  std::atomic<std::size_t> live_{0};
  std::atomic<std::size_t> closed_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct Round {
  double p50 = NAN, p99 = NAN, kib_per_stream = NAN, open_seconds = NAN;
  long threads = -1;
  std::size_t live = 0;
  bool refused = false;
};

Round round(const Options& o) {
  Round r;
  std::unique_ptr<Server> server;
  int port = 0;
  int pid = o.pid;
  if (o.url.empty()) {
    server = std::make_unique<Server>(o.server, o.streams);
    port = server->port;
    pid = server->pid;
    if (port <= 0) {
      std::fprintf(stderr, "cannot start %s\n", o.server.c_str());
      return r;
    }
  } else {
    const auto colon = o.url.rfind(':');
    port = std::stoi(o.url.substr(colon + 1));
  }
  // A paced run that lasts longer than the round: 10 × rate sample events a second.
  const std::string body = R"({"trajectory":{"duration":600},"sample_time":0.1,"substeps":2,)"
                           R"("pso":{"particles":2,"iterations":1},"tuning":{"mode":"online","horizon":2},)"
                           R"("realtime_factor":)" + std::to_string(o.rate) + "}";
  const std::string posted = request(port, "POST", "/api/runs", body);
  std::smatch match;
  if (!std::regex_search(posted, match, std::regex(R"re("id":"([^"]+)")re"))) {
    std::fprintf(stderr, "cannot start a run: %s\n", posted.c_str());
    return r;
  }
  const std::string id = match[1];
  CpuJobs jobs(o.cpu_jobs);
  std::this_thread::sleep_for(300ms);
  const long rss_before = pid > 0 ? status_field(pid, "VmRSS") : -1;

  const std::string get = "GET /api/runs/" + id + "/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  std::vector<int> fds;
  const auto opened = Clock::now();
  for (int i = 0; i < o.streams; ++i) {
    const int fd = connect_to(port);
    if (fd < 0 || !send_all(fd, get)) {
      std::fprintf(stderr, "stream %d: cannot connect (%s)\n", i + 1, std::strerror(errno));
      if (fd >= 0) ::close(fd);
      break;
    }
    fds.push_back(fd);
  }
  {
    Readers readers(fds);
    const auto deadline = Clock::now() + 120s;
    while (readers.live() + readers.closed() < fds.size() && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
    r.open_seconds = std::chrono::duration<double>(Clock::now() - opened).count();
    r.live = readers.live();
    std::this_thread::sleep_for(1s);  // settled: workers idle, batches flowing
    if (pid > 0) {
      r.kib_per_stream = static_cast<double>(status_field(pid, "VmRSS") - rss_before) / static_cast<double>(std::max<std::size_t>(1, r.live));
      r.threads = status_field(pid, "Threads");
    }
    std::vector<double> latencies;
    for (int i = 0; i < o.requests; ++i) {
      const double ms = health_ms(port);
      if (!std::isnan(ms)) latencies.push_back(ms);
    }
    r.p50 = percentile(latencies, 50);
    r.p99 = percentile(latencies, 99);
    if (latencies.size() < static_cast<std::size_t>(o.requests)) {
      std::fprintf(stderr, "%zu of %d health requests failed\n", o.requests - latencies.size(), o.requests);
    }
    // One stream past the cap.
    const std::string refused = request(port, "GET", "/api/runs/" + id + "/events");
    r.refused = refused.rfind("HTTP/1.1 503", 0) == 0 && refused.find("Retry-After") != std::string::npos;
    if (readers.closed() > 0) std::fprintf(stderr, "%zu streams closed during the round\n", readers.closed());
  }
  for (int fd : fds) ::close(fd);
  request(port, "DELETE", "/api/runs/" + id);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  // Each stream is a descriptor here (and one in the server, which raises its own limit).
  rlimit limit{};
  if (::getrlimit(RLIMIT_NOFILE, &limit) == 0) {
    limit.rlim_cur = limit.rlim_max;
    ::setrlimit(RLIMIT_NOFILE, &limit);
    if (limit.rlim_cur != RLIM_INFINITY && limit.rlim_cur < static_cast<rlim_t>(o.streams + 64)) {
      std::fprintf(stderr, "open files: the hard limit %llu cannot hold %d streams (ulimit -Hn)\n",
                   static_cast<unsigned long long>(limit.rlim_cur), o.streams);
      return 1;
    }
  }
  std::vector<double> p50s, p99s, kibs, threads, opens;
  int refused = 0;
  bool all_live = true;
  for (int i = 1; i <= o.rounds; ++i) {
    const Round r = round(o);
    std::printf("round %d: %zu/%d streams live (opened in %.1f s), %d CPU-bound jobs beside; /api/health "
                "p50 %.1f ms, p99 %.1f ms (%d requests); %.1f KiB RSS per stream; %ld server threads; "
                "stream %d %s\n",
                i, r.live, o.streams, r.open_seconds, o.cpu_jobs, r.p50, r.p99, o.requests, r.kib_per_stream,
                r.threads, o.streams + 1, r.refused ? "got 503 with Retry-After" : "was NOT refused with 503");
    std::fflush(stdout);
    p50s.push_back(r.p50);
    p99s.push_back(r.p99);
    kibs.push_back(r.kib_per_stream);
    threads.push_back(static_cast<double>(r.threads));
    opens.push_back(r.open_seconds);
    refused += r.refused;
    all_live = all_live && r.live == static_cast<std::size_t>(o.streams);
  }
  std::printf("median of %d rounds, %d streams, %d CPU-bound jobs: health p50 %.1f ms, p99 %.1f ms; "
              "%.1f KiB RSS per stream; %.0f server threads; opened in %.1f s; stream %d refused with 503 "
              "in %d of %d rounds\n",
              o.rounds, o.streams, o.cpu_jobs, median(p50s), median(p99s), median(kibs), median(threads),
              median(opens), o.streams + 1, refused, o.rounds);
  return all_live && refused == o.rounds ? 0 : 1;
}
