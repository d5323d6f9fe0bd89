// cdnc-server: the tuning service and live dashboard host. Flags → ServerConfig → HttpServer;
// SIGTERM or SIGINT stop it within a second, open event streams included.
#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "cdnc/server/http_server.hpp"
#include "cdnc/tuning/tuning.hpp"

namespace {

using cdnc::server::ServerConfig;
using cdnc::server::kMaxStreamsLimit;

//! After SIGTERM, cdnc-server exits when every thread is done or this much later, whichever
//! comes first. What may remain then is an idle keep-alive connection (httplib waits for its
//! timeout) or a core iteration that has not reached its next cancellation check.
constexpr std::chrono::milliseconds kStopDeadline{500};

void print_help(const ServerConfig& d) {
  std::printf(
      "Usage: cdnc-server [options]\n"
      "\n"
      "Tuning service for the cognitive dynamic neural controller: REST API under /api,\n"
      "live server-sent events per run, and the dashboard's static files at /.\n"
      "\n"
      "Options:\n"
      "  --host HOST            address to listen on (default %s; 0.0.0.0 for all)\n"
      "  --port PORT            TCP port (default %d; 0 picks a free port, see the log)\n"
      "  --web-root DIR         static files served at / (default %s)\n"
      "  --max-runs N           runs and studies executing at once (default: hardware cores,\n"
      "                         %d here); paced runs (realtime_factor > 0) have slots of\n"
      "                         their own, max(8, 4 x N)\n"
      "  --max-queued N         runs and studies waiting at most; beyond, a POST is 503\n"
      "                         (default %d)\n"
      "  --max-finished N       finished runs kept, and as many finished studies, oldest\n"
      "                         dropped first (default %d)\n"
      "  --max-data-mb N        stored runs and studies take at most N MiB, oldest finished\n"
      "                         dropped first, studies before runs\n"
      "                         (default %d; 0 = no limit)\n"
      "  --data-dir DIR         keep runs and studies in DIR/runs.sqlite3 across restarts\n"
      "                         (default %s, relative to the working directory); \"\" keeps\n"
      "                         them in memory\n"
      "  --tuning-threads N     threads of the tuning pool every run shares (default: cores)\n"
      "  --http-threads N       worker threads for requests other than event streams\n"
      "                         (default %d; made on demand, retired when idle)\n"
      "  --max-body-bytes N     request bodies of at most N bytes; beyond, 413 (default %zu)\n"
      "  --max-streams N        open event streams and long polls at most (1 ... 20000);\n"
      "                         beyond, 503 with Retry-After (default %d; one epoll thread\n"
      "                         holds them; under TLS each holds a thread, at most 256)\n"
      "  --read-timeout SECONDS a request head must arrive within this, an idle connection\n"
      "                         is closed after it (default %.0f)\n"
      "  --body-timeout SECONDS a request's body must arrive within this after its head\n"
      "                         (default %.0f)\n"
      "  --simulate-timeout SECONDS a POST /api/simulate computes at most this long, then\n"
      "                         answers 503 (default %.0f; `cdnc simulate` has none)\n"
      "  --write-timeout SECONDS a client that takes nothing for this long is dropped, an\n"
      "                         event stream that stopped reading included (default %.0f)\n"
      "  --keep-alive SECONDS   comment sent on idle event streams (default %.0f)\n"
      "  --event-interval MS    an event stream writes at most once per MS milliseconds,\n"
      "                         a busy run's events in batches, `done` at once (0 … 250,\n"
      "                         default %d; 0 = each event as it comes)\n"
      "\n"
      "Access (docs/operations.md, \"Access control\"):\n"
      "  --token-file PATH      the full token (grants everything) is in PATH; also --token\n"
      "                         TOKEN or the CDNC_TOKEN variable\n"
      "  --read-token-file PATH a read-only token (a POST or DELETE with it is a 403); also\n"
      "                         --read-token TOKEN or CDNC_READ_TOKEN\n"
      "  --no-auth              no token even when bound beyond loopback (a warning is\n"
      "                         logged); without a token such a bind makes one and logs\n"
      "                         the dashboard's sign-in URL once\n"
      "  --session-hours H      a browser session's life (default %.0f)\n"
      "  --auth-failures N      failed authentications a client address may make a minute;\n"
      "                         beyond, 429 with Retry-After (default %d)\n"
      "  --max-runs-per-minute N  runs, comparisons and studies a role and address may\n"
      "                         start a minute; beyond, 429 (default 0: no limit)\n"
      "  --cors-origin ORIGIN   allow cross-origin requests from ORIGIN (repeatable);\n"
      "                         none by default\n"
      "  --allowed-host NAME    without a token, also answer requests whose Host is NAME\n"
      "                         (repeatable; loopback names, IP addresses and --host\n"
      "                         always are): the guard against DNS rebinding\n"
      "  --tls-cert PEM         serve HTTPS only, with this certificate (and --tls-key)\n"
      "  --tls-key PEM          the certificate's private key\n"
      "\n"
      "  --log-level LEVEL      trace, debug, info, warn, error or off (default info)\n"
      "  --version              print the version and exit\n"
      "  -h, --help             print this help and exit\n",
      d.host.c_str(), d.port, cdnc::server::default_web_root().c_str(), cdnc::server::hardware_cores(),
      d.max_queued_jobs, d.max_finished_jobs, d.max_data_mb, d.data_dir.c_str(), d.http_threads,
      d.max_body_bytes, d.max_streams, std::chrono::duration<double>(d.read_timeout).count(),
      std::chrono::duration<double>(d.body_timeout).count(),
      std::chrono::duration<double>(d.simulate_timeout).count(),
      std::chrono::duration<double>(d.write_timeout).count(),
      std::chrono::duration<double>(d.keep_alive_interval).count(),
      static_cast<int>(d.event_interval.count()),
      std::chrono::duration<double, std::ratio<3600>>(d.access.session_ttl).count(),
      d.access.failures_per_minute);
}

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "cdnc-server: %s (see --help)\n", message.c_str());
  std::exit(2);
}

int parse_int(std::string_view flag, std::string_view text, int min, int max) {
  int value = 0;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || value < min ||
      value > max) {
    usage_error(std::string(flag) + " takes an integer in [" + std::to_string(min) + ", " +
                std::to_string(max) + "], got \"" + std::string(text) + "\"");
  }
  return value;
}

double parse_seconds(std::string_view flag, const std::string& text) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !(value >= 0.01) ||
      !(value <= 3600)) {
    usage_error(std::string(flag) + " takes seconds in [0.01, 3600], got \"" + text + "\"");
  }
  return value;
}

ServerConfig parse_flags(int argc, char** argv) {
  ServerConfig config;
  for (int i = 1; i < argc; ++i) {
    const std::string_view flag = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(std::string(flag) + " needs a value");
      return argv[++i];
    };
    if (flag == "-h" || flag == "--help") {
      print_help(config);
      std::exit(0);
    } else if (flag == "--version") {
      std::printf("cdnc-server %s\n", cdnc::server::version());
      std::exit(0);
    } else if (flag == "--host") {
      config.host = value();
    } else if (flag == "--port") {
      config.port = parse_int(flag, value(), 0, 65535);
    } else if (flag == "--web-root") {
      config.web_root = value();
      if (!std::filesystem::is_directory(config.web_root)) {
        usage_error("--web-root " + config.web_root + " is not a directory");
      }
    } else if (flag == "--max-runs") {
      config.max_concurrent_runs = parse_int(flag, value(), 1, 256);
    } else if (flag == "--max-queued") {
      config.max_queued_jobs = parse_int(flag, value(), 0, 10000);
    } else if (flag == "--max-finished") {
      config.max_finished_jobs = parse_int(flag, value(), 0, 1000000);
    } else if (flag == "--max-data-mb") {
      config.max_data_mb = parse_int(flag, value(), 0, 1 << 20);
    } else if (flag == "--data-dir") {
      config.data_dir = value();
    } else if (flag == "--tuning-threads") {
      config.tuning_threads = parse_int(flag, value(), 1, 256);
    } else if (flag == "--http-threads") {
      config.http_threads = parse_int(flag, value(), 8, 4096);
    } else if (flag == "--max-body-bytes") {
      config.max_body_bytes = static_cast<std::size_t>(parse_int(flag, value(), 1024, 1 << 30));
    } else if (flag == "--max-streams") {
      config.max_streams = parse_int(flag, value(), 1, kMaxStreamsLimit);
    } else if (flag == "--read-timeout") {
      config.read_timeout = std::chrono::milliseconds(
          static_cast<long long>(parse_seconds(flag, value()) * 1000.0));
    } else if (flag == "--body-timeout") {
      config.body_timeout = std::chrono::milliseconds(
          static_cast<long long>(parse_seconds(flag, value()) * 1000.0));
    } else if (flag == "--simulate-timeout") {
      config.simulate_timeout = std::chrono::milliseconds(
          static_cast<long long>(parse_seconds(flag, value()) * 1000.0));
    } else if (flag == "--write-timeout") {
      config.write_timeout = std::chrono::milliseconds(
          static_cast<long long>(parse_seconds(flag, value()) * 1000.0));
    } else if (flag == "--keep-alive") {
      config.keep_alive_interval = std::chrono::milliseconds(
          static_cast<long long>(parse_seconds(flag, value()) * 1000.0));
    } else if (flag == "--event-interval") {
      config.event_interval = std::chrono::milliseconds(parse_int(flag, value(), 0, 250));
    } else if (flag == "--token") {
      config.access.token = value();
    } else if (flag == "--token-file") {
      config.access.token_file = value();
    } else if (flag == "--read-token") {
      config.access.read_token = value();
    } else if (flag == "--read-token-file") {
      config.access.read_token_file = value();
    } else if (flag == "--no-auth") {
      config.access.no_auth = true;
    } else if (flag == "--session-hours") {
      const std::string text = value();
      char* end = nullptr;
      const double hours = std::strtod(text.c_str(), &end);
      if (text.empty() || end != text.c_str() + text.size() || !(hours >= 0.0001) || !(hours <= 8760)) {
        usage_error("--session-hours takes hours in [0.0001, 8760], got \"" + text + "\"");
      }
      config.access.session_ttl = std::chrono::seconds(std::max(1LL, std::llround(hours * 3600.0)));
    } else if (flag == "--auth-failures") {
      config.access.failures_per_minute = parse_int(flag, value(), 1, 1000000);
    } else if (flag == "--max-runs-per-minute") {
      config.access.max_runs_per_minute = parse_int(flag, value(), 0, 1000000);
    } else if (flag == "--cors-origin") {
      config.access.cors_origins.push_back(value());
    } else if (flag == "--allowed-host") {
      config.access.allowed_hosts.push_back(value());
    } else if (flag == "--tls-cert") {
      config.tls_cert = value();
    } else if (flag == "--tls-key") {
      config.tls_key = value();
    } else if (flag == "--log-level") {
      const std::string level = value();
      const auto parsed = spdlog::level::from_str(level);
      if (parsed == spdlog::level::off && level != "off") {
        usage_error("--log-level takes trace, debug, info, warn, error or off, got \"" + level +
                    "\"");
      }
      spdlog::set_level(parsed);
    } else {
      usage_error("unknown option \"" + std::string(flag) + "\"");
    }
  }
  if (config.tls_cert.empty() != config.tls_key.empty()) {
    usage_error("--tls-cert and --tls-key go together");
  }
  return config;
}

//! Every connection is a descriptor: raise the soft limit to the hard one (often 1024 and
//! 1048576) and say what it is, with a warning if it cannot hold the configured streams.
void raise_open_file_limit(const ServerConfig& config) {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) != 0) return;
  const rlim_t before = limit.rlim_cur;
  if (limit.rlim_cur != limit.rlim_max) {
    limit.rlim_cur = limit.rlim_max;
    if (setrlimit(RLIMIT_NOFILE, &limit) != 0) getrlimit(RLIMIT_NOFILE, &limit);
  }
  spdlog::info("open files: soft limit {} (was {}, hard limit {})",
               static_cast<unsigned long long>(limit.rlim_cur),
               static_cast<unsigned long long>(before),
               static_cast<unsigned long long>(limit.rlim_max));
  const auto wanted = static_cast<rlim_t>(config.max_streams + config.http_threads + 64);
  if (limit.rlim_cur != RLIM_INFINITY && limit.rlim_cur < wanted) {
    spdlog::warn("open files: {} descriptors cannot hold {} streams and {} other requests; "
                 "raise the hard limit (ulimit -Hn) or lower --max-streams",
                 static_cast<unsigned long long>(limit.rlim_cur), config.max_streams,
                 config.http_threads);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const ServerConfig config = parse_flags(argc, argv);
  raise_open_file_limit(config);
  // The data directory and database hold every configuration and result: 0700 / 0600, the
  // SQLite journal files included (they are created later, under this mask).
  ::umask(077);

  // Signals are taken by sigwait() below: block them before any thread starts so that every
  // thread inherits the mask. A client that goes away must not kill the process either.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  // A data directory that is damaged or cannot be written stops the server here: no silent
  // fallback to memory.
  std::unique_ptr<cdnc::server::HttpServer> server_ptr;
  try {
    server_ptr = std::make_unique<cdnc::server::HttpServer>(config);
  } catch (const std::invalid_argument& e) {
    spdlog::critical("{}", e.what());
    spdlog::default_logger()->flush();
    return 2;
  } catch (const std::exception& e) {
    spdlog::critical("cannot use the data directory \"{}\": {}", config.data_dir, e.what());
    spdlog::default_logger()->flush();
    return 1;
  }
  cdnc::server::HttpServer& server = *server_ptr;
  int port = 0;
  try {
    port = server.bind();
  } catch (const std::exception& e) {
    spdlog::critical("{}", e.what());
    return 1;
  }
  const ServerConfig& used = server.config();
  spdlog::info("cdnc-server {} listening on {}://{}:{} (web root {}, runs in {}, {} concurrent "
               "runs sharing {} tuning threads, up to {} event streams and {} other requests at "
               "once)",
               cdnc::server::version(), used.tls_cert.empty() ? "http" : "https", used.host, port,
               used.web_root,
               server.store_location(), used.max_concurrent_runs, used.tuning_threads,
               used.max_streams, used.http_threads);
  if (used.tuning_threads > cdnc::kMaxSearchThreads) {
    // An online search has at most kMaxSearchThreads shares of its swarm; the rest of the pool
    // serves the other runs.
    spdlog::info("one online run scores its swarm on at most {} of the {} tuning threads; the others "
                 "serve concurrent runs",
                 cdnc::kMaxSearchThreads, used.tuning_threads);
  }
  if (const auto url = server.sign_in_url()) {
    // The one line that holds a token: the operator needs it to open the dashboard.
    spdlog::warn("no token was configured for a bind beyond loopback, so this one was made; "
                 "open the dashboard at {}", *url);
  }
  spdlog::default_logger()->flush();

  bool listen_failed = false;
  std::thread listener([&] {
    listen_failed = !server.listen();
    // If listening ends on its own, wake the signal wait below.
    kill(getpid(), SIGTERM);
  });

  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  const auto stop_start = std::chrono::steady_clock::now();
  spdlog::info("stopping (signal {})", signal_number);

  // A watchdog keeps the promise of stopping within a second even if an idle keep-alive
  // connection or a long core iteration would hold a thread longer. Runs are cancelled and
  // streams have sent their last events by then.
  std::mutex mutex;
  std::condition_variable stopped_cv;
  bool stopped = false;
  std::thread watchdog([&] {
    std::unique_lock lock(mutex);
    if (!stopped_cv.wait_for(lock, kStopDeadline, [&] { return stopped; })) {
      spdlog::info("exiting after {} ms with idle connections or a run still winding down",
                   kStopDeadline.count());
      spdlog::default_logger()->flush();
      std::_Exit(0);
    }
  });

  server.stop();         // cancels the runs, lets the streams finish, stops listening
  server.join_runs();    // joins the run workers
  listener.join();       // joins the HTTP threads
  {
    std::lock_guard lock(mutex);
    stopped = true;
  }
  stopped_cv.notify_all();
  watchdog.join();
  spdlog::info("stopped in {:.0f} ms",
               std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                         stop_start)
                   .count());
  spdlog::default_logger()->flush();
  return listen_failed ? 1 : 0;
}
