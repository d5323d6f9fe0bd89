#pragma once
// Everything cdnc-server can be told on its command line, with the defaults it runs with.

#include <chrono>
#include <cstddef>
#include <string>
#include <vector>

namespace cdnc::server {

//! Who may use the API (docs/operations.md, "Access control"). A token is a secret string; the
//! files hold one token each (surrounding whitespace ignored).
struct AccessConfig {
  std::string token;            ///< grants everything (--token, --token-file, CDNC_TOKEN)
  std::string read_token;       ///< may read, not change (--read-token, …, CDNC_READ_TOKEN)
  std::string token_file;       ///< read at start into `token`
  std::string read_token_file;  ///< read at start into `read_token`
  bool no_auth = false;         ///< no token even on a non-loopback bind (logged as a warning)
  std::chrono::seconds session_ttl{12 * 3600};  ///< a browser session's life
  int failures_per_minute = 10; ///< failed authentications per client address; beyond, 429
  int max_runs_per_minute = 0;  ///< POSTs that queue work per role and address; 0 = no limit
  std::vector<std::string> cors_origins;  ///< origins allowed cross-origin requests
  //! Host names (without port) a request may name in its Host header when no token is
  //! configured, beside the loopback names, IP literals and the bound address: the guard
  //! against DNS rebinding (--allowed-host). With a token the token is the guard.
  std::vector<std::string> allowed_hosts;
  int max_sessions_per_token = 64;  ///< sign-ins kept per token; a new one drops the oldest
};

//! --max-streams at most: what the StreamLoop (one epoll thread) has been measured to hold on a
//! 2-core machine with short requests still answered at once, 10,000 streams (bench/streams),
//! and a margin. Each stream is also a descriptor: the open-file limit must hold them.
inline constexpr int kMaxStreamsLimit = 20000;
//! Under TLS (httplib's own pool, a thread a connection) at most this many threads beyond
//! --http-threads go to event streams and long polls, whatever --max-streams says.
inline constexpr int kMaxTlsStreamThreads = 256;

//! Hardware threads, at least 1.
int hardware_cores();

struct ServerConfig {
  std::string host = "127.0.0.1";
  int port = 8080;                     ///< 0 = any free port (printed on stdout)
  std::string web_root;                ///< static files at `/`; empty = the bundled web/ dir
  int max_concurrent_runs = 0;         ///< worker threads; 0 = one per hardware core
  int max_queued_jobs = 64;            ///< --max-queued: queued runs, studies and comparisons at
                                       ///< most; a POST beyond answers 503
  int max_finished_jobs = 1000;        ///< --max-finished: finished runs kept, and as many
                                       ///< finished studies; the oldest is dropped first
  int max_data_mb = 1024;              ///< stored runs at most this many MiB; the oldest finished
                                       ///< is dropped first; 0 = no limit
  std::string data_dir = "data";       ///< the runs' SQLite database; empty = memory only
  int tuning_threads = 0;              ///< threads of the one tuning pool all runs share; 0 = cores
  int http_threads = 128;              ///< worker threads for requests other than event streams
  int max_streams = 1000;              ///< open event streams and long polls at most (1 …
                                       ///< kMaxStreamsLimit); beyond, 503 + Retry-After
  std::chrono::milliseconds read_timeout{5000};  ///< a request head must arrive within this
  std::chrono::milliseconds write_timeout{5000}; ///< a client that reads nothing for this is dropped
  std::chrono::milliseconds keep_alive_timeout{5000}; ///< idle time between requests on a connection
  std::size_t max_body_bytes = 1 << 20; ///< larger request bodies get 413
  std::chrono::milliseconds body_timeout{10000}; ///< a request's body must arrive within this
  //! A POST /api/simulate computes for at most this long, then answers 503 (`cdnc simulate` has no limit).
  std::chrono::milliseconds simulate_timeout{60000};
  std::chrono::milliseconds keep_alive_interval{15000}; ///< SSE comment on idle streams
  //! How often a stream with a thread of its own (TLS) checks for shutdown; the StreamLoop's
  //! streams do not poll.
  std::chrono::milliseconds stream_poll{100};
  //! An event stream writes at most once per interval: the events of a busy run go out in
  //! batches, an event after a quiet spell at once, `done` always at once; 0 = every event
  //! as it comes.
  std::chrono::milliseconds event_interval{25};
  AccessConfig access;
  std::string tls_cert;                ///< PEM certificate: serve HTTPS only; empty = HTTP
  std::string tls_key;                 ///< PEM private key of tls_cert
};

//! Fills in the "0 = automatic" fields.
ServerConfig resolved(ServerConfig config);

}  // namespace cdnc::server
