#pragma once
// The server-sent events of a run or a study (private to cdnc_server):
//
//  - An append-only log that every subscriber reads from its own cursor, so a slow or late
//    subscriber loses nothing and never holds up the job or the others.
//  - Events are kept formatted as sent ("id: …\nevent: …\ndata: …\n\n"), as the store keeps them,
//    each in a reference-counted string (EventText): every subscriber sends the same bytes, and
//    the one that writes them holds no lock of the log while it does.
//  - A subscriber is sent only the events the store already holds (mark_stored): after a crash
//    the `interrupted` status and `done` that recovery appends to the stored log then carry ids
//    above every id that was ever sent, so a client that resumes from its last id gets them.
//  - A subscriber that resumes at or after a closed log's last id gets its `done` event again,
//    so it ends the way a subscriber that read the whole log does.
//  - Readiness is pushed: subscribe() registers a wake-up that mark_stored() and close() call
//    when there is something new to send (the event loop of http/stream_loop.hpp), so no stream
//    polls. read_after() waits on the log instead, for a subscriber with a thread of its own
//    (the TLS transport).

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace cdnc::server {

//! trial: studies; plan: an mpc run's plan of a sample (before its sample event); prediction:
//! an online-tuned run's predicted horizon of a sample (before its sample event).
enum class EventType { sample, iteration, swarm, status, done, trial, plan, prediction };

const char* to_string(EventType type);

//! One SSE message: "id: <id>\nevent: <type>\ndata: <data>\n\n". `data` must be one line.
std::string format_event(std::uint64_t id, EventType type, std::string_view data);

//! The `status` and `done` events of concatenated formatted events (what `?only=status`
//! streams), in order.
std::string status_events(std::string_view text);

//! The comment that keeps an idle stream (and the proxies on its way) from timing out.
inline constexpr std::string_view kKeepAliveComment = ": keep-alive\n\n";

//! A formatted event, shared by the log and every subscriber that is sending it.
using EventText = std::shared_ptr<const std::string>;

//! Events of one run, ids 1, 2, 3 …; the `done` event is the last.
class EventLog {
 public:
  EventLog() = default;
  //! A closed log of stored events (formatted as format_event made them).
  explicit EventLog(std::vector<std::string> events);
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;

  //! The store holds the first `count` events: subscribers may be sent them now.
  void mark_stored(std::uint64_t count);

  //! Appends an event; returns its id, or 0 once the log is closed.
  std::uint64_t append(EventType type, std::string_view data);
  //! Appends a last `status` event and the `done` event together (a subscriber woken by one
  //! sees both) and closes the log; false if it was already closed.
  bool close(std::string_view status_data, std::string_view done_data);

  //! What a subscriber at a cursor (the last id it has) may send now, without waiting.
  struct Chunks {
    std::vector<EventText> events;  ///< stored events after the cursor (possibly none)
    std::uint64_t last_id = 0;      ///< the new cursor (past filtered-out events too)
    bool finished = false;          ///< the log is closed and the subscriber has every event
  };
  //! The stored events after `cursor`: at most `max_bytes` of them (at least one, if any).
  //! `only_status`: status and done events alone, the cursor moving past the others.
  Chunks take_after(std::uint64_t cursor, std::size_t max_bytes = kMaxBatchBytes,
                    bool only_status = false) const;
  //! Whether a subscriber at `cursor` has something to send: stored events past it, or the
  //! log's end (complete: closed, every event stored).
  struct News {
    bool events = false;
    bool complete = false;
  };
  News news(std::uint64_t cursor) const;

  //! Called (under the log's lock: it must be quick and must not call back into the log) each
  //! time more events are stored, and at close(). Returns a token for unsubscribe();
  //! after unsubscribe() returns, the wake-up is never called again.
  using Wake = std::function<void()>;
  std::uint64_t subscribe(Wake wake) const;
  void unsubscribe(std::uint64_t token) const;
  std::size_t subscribers() const;

  //! What a subscriber with a thread of its own gets next: the batch of take_after(), text.
  struct Batch {
    std::string text;          ///< formatted events after the cursor (possibly none)
    std::uint64_t last_id = 0; ///< the new cursor
    bool finished = false;     ///< the log is closed and the subscriber has every event
  };
  //! take_after(cursor), waiting up to `timeout` for a first event to arrive. Once one is there,
  //! it waits on until `not_before` (or the log is complete) for more: a subscriber that sets it
  //! to its last write + an interval gets one batch an interval however fast events come, and
  //! each event at once after a quiet spell.
  Batch read_after(std::uint64_t cursor, std::chrono::milliseconds timeout,
                   std::chrono::steady_clock::time_point not_before = {},
                   std::size_t max_bytes = kMaxBatchBytes, bool only_status = false) const;

  //! Copies of the formatted events after the first `count`.
  std::vector<std::string> events_after(std::uint64_t count) const;

  std::uint64_t size() const;
  bool closed() const;
  //! Waits until the log is closed or `deadline` passes; whether it is closed. Appends do not
  //! wake it.
  bool wait_closed(std::chrono::steady_clock::time_point deadline) const;

  //! A batch is cut after the event that reaches this many bytes.
  static constexpr std::size_t kMaxBatchBytes = 256 * 1024;

 private:
  struct Entry {
    EventText text;
    bool status = false;  ///< a status or done event (what ?only=status keeps)
  };
  Chunks take_locked(std::uint64_t cursor, std::size_t max_bytes, bool only_status) const;
  void wake_locked() const;
  //! Closed and every event stored: a subscriber past the last one is done.
  bool complete_locked() const { return closed_ && stored_ >= events_.size(); }

  mutable std::mutex mutex_;
  //! Threaded subscribers waiting for a first new event (read_after). mark_stored() wakes them,
  //! and only when there are any.
  mutable std::condition_variable stored_cv_;
  //! Threaded subscribers gathering a batch until their `not_before`, and wait_closed(): woken
  //! by close() and by the log becoming complete alone, so a run appending hundreds of events a
  //! second does not wake every one of them hundreds of times.
  mutable std::condition_variable ended_cv_;
  mutable int waiting_ = 0;  ///< threads waiting on stored_cv_
  std::vector<Entry> events_; ///< events_[i] has id i + 1
  std::uint64_t stored_ = 0;  ///< events_[0, stored_) are in the store: they may be sent
  bool closed_ = false;
  mutable std::map<std::uint64_t, Wake> wakes_;  ///< by token
  mutable std::uint64_t next_token_ = 1;
};

}  // namespace cdnc::server
