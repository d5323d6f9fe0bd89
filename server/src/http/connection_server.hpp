#pragma once
// How cdnc-server holds its connections (private to cdnc_server).
//
// cpp-httplib 0.11.4 gives every connection a pool thread for its whole life: an idle keep-alive
// socket, a client that sends half a request and waits, and an event stream each hold one, so a
// few hundred of them starve /api/health. Here the library keeps its routing and its request
// parser (process_request), and this file takes over the socket around them:
//
//  - HeadWaiter: one epoll thread holds every connection that has no complete request head yet
//    (new, idle between keep-alive requests, or half-sent). It peeks at the bytes that arrived,
//    answers 414 / 431 for a request line or header block over the limit, drops a connection
//    whose head is not complete within the read timeout (408 if it had sent anything), and
//    hands a connection to a worker only once its whole head is in the socket buffer.
//  - WorkerPool: threads made on demand up to a cap, retired after a while idle. A worker
//    serves one request, then gives the connection back to the HeadWaiter for its next request.
//  - StreamLoop (stream_loop.hpp): an event stream or a long poll leaves its worker once its
//    response head is written; one epoll thread holds them all, and gives each connection back
//    to the HeadWaiter when its response is complete.
//  - ConnectionStream: the httplib::Stream a worker reads and writes through: reads never
//    block longer than the read timeout nor past the request's deadline, writes never longer
//    than the write timeout (a subscriber that stops reading is dropped after it).

#include <httplib.h>

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "http/stream_loop.hpp"

namespace cdnc::server {

using std::chrono::milliseconds;
using SteadyTime = std::chrono::steady_clock::time_point;

//! Worker threads at most when nothing sets them: the default --http-threads (128). Event
//! streams and long polls hold none (the StreamLoop has them). HttpServer sets the cap from the
//! configuration.
inline constexpr std::size_t kDefaultMaxThreads = 128;
//! A connection answered with an error and shut down for writing is read and discarded for at
//! most this long, so that the client reads the answer before its socket is reset.
inline constexpr std::chrono::seconds kLinger{2};
//! Readiness events the HeadWaiter takes from one epoll_wait (more wait for the next call).
inline constexpr int kEpollBatch = 256;
//! The HeadWaiter wakes at least this often (to see stop()) when no deadline is nearer.
inline constexpr milliseconds kWaiterTick{1000};

struct ConnectionLimits {
  milliseconds read_timeout{5000};       ///< a request head must be complete within this
  milliseconds body_timeout{30000};      ///< …and its body within this after the head
  milliseconds write_timeout{5000};      ///< a write that makes no progress for this fails
  milliseconds keep_alive_timeout{5000}; ///< idle time allowed between requests
  int max_requests_per_connection = 100;
  std::size_t max_request_line = 8192;   ///< bytes, without CRLF; beyond: 414
  std::size_t max_header_bytes = 32768;  ///< the header lines after the request line; beyond: 431
  std::size_t max_threads = kDefaultMaxThreads; ///< worker threads at most
  std::size_t kept_threads = 4;          ///< idle workers kept instead of retired
  milliseconds retire_after{30000};      ///< an idle worker beyond kept_threads exits after this
  //! Header lines ("Name: value\r\n" each) that the answers written here (400, 408, 414, 431)
  //! carry besides their own: the security headers every other answer has.
  std::string extra_headers;
};

//! Asks the connection front to close the connection once the response being written on this
//! thread is out, and to discard (for at most kLinger) whatever the client still sends: a
//! refused request's unread body must never be read as the next request. The response should
//! say `Connection: close`. On the TLS transport (httplib's own loop) the post-routing handler
//! ends the connection through end_tls_connection_after_response (tls_transport.hpp).
void close_after_response();
//! Whether close_after_response() was called for the request being served on this thread.
bool close_after_response_requested();
//! Forgets a request of an earlier request on this thread (httplib's own TLS loop reuses it).
void reset_close_after_response();

//! The one place that works around cpp-httplib 0.11.4, which keeps a connection on the thread
//! that serves it until the response is complete and cannot hand a socket back. On the plain
//! transport (ConnectionServer) these turn `res` into a response whose head httplib writes as
//! usual (status, the security and access headers, the post-routing ones) and whose body the
//! StreamLoop writes afterwards: a content provider that, called once the head is out, notes
//! the hand-off on this thread and stops httplib, so that ConnectionServer::serve passes the
//! socket to the loop instead of back to the HeadWaiter. False on the TLS transport (httplib's
//! own loop), where the caller serves the response on its thread; `spec` is then untouched.
//!
//! An event stream: text/event-stream, chunked (httplib never compresses that type).
bool hand_stream_to_loop(httplib::Response& res, StreamSpec& spec);
//! A long poll (spec.answer and spec.until set): `content_type`, its head captured rather than
//! written (with a stand-in Content-Length, so that httplib neither chunks nor compresses it),
//! and written by the loop, with the answer's length, once the log is closed or `until` passes.
//! A HEAD request must not be handed over (it gets no body).
bool hand_long_poll_to_loop(httplib::Response& res, StreamSpec& spec, const std::string& content_type);

//! Why a request head as received is refused before httplib parses it, or empty when it is
//! well formed: a bare CR or LF (not CRLF), a folded header line, a NUL or another control byte,
//! a header name with whitespace, or framing headers that are not one Content-Length of digits
//! or Transfer-Encoding: chunked alone. httplib skips a header line that does not end in CRLF
//! and drops one with an empty value, where a proxy may honour either.
std::string head_framing_problem(std::string_view head);

//! A whole error answer written by the connection front itself: JSON {"error", "field": null},
//! `Connection: close` and `extra_headers`. `message` must need no JSON escaping.
std::string connection_error_response(int status, const std::string& message,
                                      const std::string& extra_headers);

//! Shuts a socket down both ways and closes it.
void close_socket(int socket);

//! Threads made on demand up to a cap; jobs wait in order when all are busy.
class WorkerPool {
 public:
  WorkerPool(std::size_t max_threads, std::size_t kept_threads, milliseconds retire_after);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  //! Queues a job; false once shut down (the job is not run).
  bool submit(std::function<void()> job);
  //! Runs the jobs still queued, then joins every thread. Idempotent.
  void shutdown();

  std::size_t threads() const;
  std::size_t busy() const;

 private:
  void work();
  void join_retired_locked();

  const std::size_t max_threads_;
  const std::size_t kept_threads_;
  const milliseconds retire_after_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  std::map<std::thread::id, std::thread> threads_;
  std::vector<std::thread::id> retired_;  ///< exited their loop; joined at the next spawn
  std::size_t idle_ = 0;
  bool stopped_ = false;
};

//! The epoll thread that holds connections until their next request head is complete.
class HeadWaiter {
 public:
  //! Called (on the waiter's thread) with a socket whose head of `head_bytes` is buffered;
  //! `served` is the number of requests the connection has had before.
  using Ready = std::function<void(int socket, std::size_t head_bytes, int served)>;

  HeadWaiter(const ConnectionLimits& limits, Ready ready);
  ~HeadWaiter();
  HeadWaiter(const HeadWaiter&) = delete;
  HeadWaiter& operator=(const HeadWaiter&) = delete;

  //! Holds `socket` until its next head is complete, or until `timeout` passes. Closes it and
  //! returns false once stopped. Any thread.
  bool add(int socket, milliseconds timeout, int served);
  //! Stops the thread and closes every socket held. Idempotent.
  void stop();
  //! Holds `socket`, already answered, only to discard what the client still sends: its
  //! writing side is shut down and it is closed when the peer closes or after kLinger. Any
  //! thread.
  void linger(int socket);
  //! Connections held.
  std::size_t size() const;

 private:
  struct Entry {
    SteadyTime deadline;
    int served = 0;
    bool got_bytes = false;  ///< part of a head arrived: a timeout then answers 408
    bool lingering = false;  ///< answered; reading and discarding until the peer closes
  };

  void loop();
  void on_readable(int socket);
  void on_deadline(int socket);
  //! Sends a short error response, shuts down writing and lingers briefly so that the client
  //! reads the answer instead of a reset (caller holds mutex_).
  void reply_and_linger_locked(int socket, Entry& entry, int status, const std::string& message);
  void set_deadline_locked(int socket, Entry& entry, SteadyTime deadline);
  void close_locked(int socket);

  const ConnectionLimits limits_;
  const Ready ready_;
  int epoll_ = -1;
  int wake_ = -1;  ///< eventfd that interrupts epoll_wait
  mutable std::mutex mutex_;
  std::map<int, Entry> entries_;
  std::set<std::pair<SteadyTime, int>> deadlines_;
  std::vector<char> peek_;
  bool stopped_ = false;
  std::thread thread_;
};

//! httplib::Server whose connections are held as described at the top of this file.
class ConnectionServer : public httplib::Server {
 public:
  explicit ConnectionServer(const ConnectionLimits& limits);
  ~ConnectionServer() override;

  //! Call after binding: widens the listen backlog (httplib's is 5, and a burst of connections
  //! would overflow it: the kernel drops SYNs, which clients retry only after a second).
  void after_bind();
  //! After listen_after_bind() has returned: closes the waiting connections, joins the
  //! workers and ends the event streams and long polls still open.
  void shutdown_connections();

  const ConnectionLimits& limits() const { return limits_; }
  std::size_t worker_threads() const { return workers_.threads(); }
  std::size_t waiting_connections() const { return waiter_.size(); }
  //! Event streams and long polls on the StreamLoop.
  std::size_t loop_streams() const { return streams_.size(); }

 private:
  //! Called by httplib's accept loop (through an inline task queue) for each new socket.
  bool process_and_close_socket(socket_t sock) override;
  //! Serves one chunked response from memory in the constructor, before any worker exists and
  //! before the real handlers are set, so
  //! that the library's function-local statics on that path (the final chunk's marker) are
  //! initialised here: ThreadSanitizer cannot see the guard of a static in the uninstrumented
  //! library and would report a race between the first two streams that end at once.
  void prime_library();
  //! A worker: one request on a connection whose head is buffered.
  void serve(int socket, std::size_t head_bytes, int served);
  bool stopping() const { return svr_sock_ == INVALID_SOCKET; }

  const ConnectionLimits limits_;
  WorkerPool workers_;
  HeadWaiter waiter_;
  StreamLoop streams_;  ///< after waiter_: it gives connections back to it
};

}  // namespace cdnc::server
