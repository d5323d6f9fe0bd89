#pragma once
// The StreamLoop (private to cdnc_server): one epoll thread that holds every event stream and
// long poll of the plain-HTTP transport once its response head is written, so that 10,000 of
// them cost no thread each and no wake-ups while nothing happens.
//
//  - A stream is a socket, a cursor into its EventLog, the bytes it has still to write and its
//    deadlines: the next batch (--event-interval after the last), the next keep-alive comment
//    and, while a write is stuck, the write timeout (a subscriber that stops reading is dropped
//    after it).
//  - The log pushes readiness: the loop subscribes once per log, and mark_stored() / close() put
//    the log on a ready list and wake the loop through an eventfd. Nothing polls.
//  - Writes are non-blocking sendmsg()s of the log's own reference-counted event texts (framed
//    as one HTTP chunk a batch); a socket whose buffer is full waits for EPOLLOUT.
//  - A long poll (`GET /api/runs/{id}?wait=S`) waits for its log to close or its deadline, then
//    writes its response (built on the loop's thread at that moment) after the head that the
//    connection front captured.
//  - When a stream has written its last chunk (or a long poll its answer), its connection goes
//    back to the HeadWaiter for its next request, as after any response.
//
// How a connection gets here from cpp-httplib is connection_server.cpp's one work-around
// (hand_stream_to_loop, hand_long_poll_to_loop).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "jobs/events.hpp"

namespace cdnc::server {

//! What a stream sends, or what a long poll waits for.
struct StreamSpec {
  //! Keeps the log alive while the stream lasts (the run or study), and whatever else must
  //! live as long: the stream's --max-streams slot is released when it is destroyed.
  std::shared_ptr<const void> hold;
  const EventLog* log = nullptr;
  std::string name;            ///< "run 3", "study 2": for the log
  std::uint64_t cursor = 0;    ///< the last event id the client has
  bool only_status = false;    ///< status and done events alone
  std::chrono::milliseconds event_interval{25};
  std::chrono::milliseconds keep_alive_interval{15000};
  //! A long poll: the response body once the log is closed or `until` has passed (its head,
  //! captured, is given to StreamLoop::add). Empty for an event stream.
  std::function<std::string()> answer;
  std::chrono::steady_clock::time_point until{};
};

class StreamLoop {
 public:
  //! Called on the loop's thread with a connection whose response is complete and that may
  //! carry another request (`served` requests so far); the callee owns the socket.
  using Reuse = std::function<void(int socket, int served)>;

  StreamLoop(std::chrono::milliseconds write_timeout, Reuse reuse);
  ~StreamLoop();
  StreamLoop(const StreamLoop&) = delete;
  StreamLoop& operator=(const StreamLoop&) = delete;

  //! Takes over `socket`. An event stream's head (chunked) is already written; a long poll's
  //! `head` is written by the loop with the body's Content-Length put in for `length_field`
  //! ("\r\nContent-Length: …\r\n" as the library wrote it). `reuse`: the connection
  //! may carry another request afterwards. Closes the socket and returns false once stopped.
  //! Any thread.
  bool add(int socket, StreamSpec spec, bool reuse, int served, std::string head = {},
           std::string length_field = {});
  //! Ends every stream and long poll (closing its socket) and joins the thread. Idempotent.
  void stop();
  //! Streams and long polls held.
  std::size_t size() const;

 private:
  struct Stream;
  struct Incoming {
    int socket;
    StreamSpec spec;
    bool reuse;
    int served;
    std::string head;
    std::string length_field;
  };
  //! The streams of one log, and the log's wake-up.
  struct Subscription {
    std::uint64_t token = 0;
    std::unordered_set<std::uint64_t> streams;
  };
  enum class Flush { done, blocked, failed };

  void loop();
  void start(Incoming incoming);
  //! Writes what is pending, then whatever the stream may send next; schedules its deadline.
  void pump(Stream& stream, std::chrono::steady_clock::time_point now);
  void pump_long_poll(Stream& stream, std::chrono::steady_clock::time_point now);
  Flush flush(Stream& stream, std::chrono::steady_clock::time_point now);
  void queue_events(Stream& stream, const std::vector<EventText>& events);
  void watch_output(Stream& stream, bool on);
  void schedule(Stream& stream, std::chrono::steady_clock::time_point when);
  //! Removes the stream; its socket goes to reuse_ (`reuse`) or is closed.
  void end(std::uint64_t id, bool reuse, const char* why);
  void wake();

  const std::chrono::milliseconds write_timeout_;
  const Reuse reuse_;
  int epoll_ = -1;
  int wake_ = -1;  ///< eventfd: new streams, ready logs, stop

  // Shared with other threads (mutex_): what the loop has still to look at.
  mutable std::mutex mutex_;
  std::vector<Incoming> incoming_;
  std::unordered_set<const EventLog*> ready_;
  bool stopped_ = false;
  std::size_t count_ = 0;  ///< streams held, incoming ones included

  // The loop's own (its thread alone touches them).
  std::unordered_map<std::uint64_t, std::unique_ptr<Stream>> streams_;
  std::unordered_map<const EventLog*, Subscription> subscriptions_;
  std::set<std::pair<std::chrono::steady_clock::time_point, std::uint64_t>> timers_;
  std::uint64_t next_id_ = 1;  ///< 0 is the eventfd's

  std::thread thread_;
};

}  // namespace cdnc::server
