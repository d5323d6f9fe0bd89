#pragma once
// The server-sent events of a run or a study (private to cdnc_server):
//
//  - An append-only log that every subscriber reads from its own cursor, so a slow or late
//    subscriber loses nothing and never holds up the job or the others.
//  - Events are kept formatted as sent ("id: …\nevent: …\ndata: …\n\n"), as the store keeps them.
//  - A subscriber is sent only the events the store already holds (mark_stored): after a crash
//    the `interrupted` status and `done` that recovery appends to the stored log then carry ids
//    above every id that was ever sent, so a client that resumes from its last id gets them.
//  - A subscriber that resumes at or after a closed log's last id gets its `done` event again,
//    so it ends the way a subscriber that read the whole log does.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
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

//! Events of one run, ids 1, 2, 3 …; the `done` event is the last.
class EventLog {
 public:
  EventLog() = default;
  //! A closed log of stored events (formatted as format_event made them).
  explicit EventLog(std::vector<std::string> events);

  //! The store holds the first `count` events: subscribers may be sent them now.
  void mark_stored(std::uint64_t count);

  //! What a subscriber at `cursor` (the last id it has) gets next.
  struct Batch {
    std::string text;          ///< formatted events after the cursor (possibly none)
    std::uint64_t last_id = 0; ///< the new cursor
    bool finished = false;     ///< the log is closed and the subscriber has every event
  };

  //! Appends an event; returns its id, or 0 once the log is closed.
  std::uint64_t append(EventType type, std::string_view data);
  //! Appends a last `status` event and the `done` event together (a subscriber woken by one
  //! sees both) and closes the log; false if it was already closed.
  bool close(std::string_view status_data, std::string_view done_data);

  //! The stored events after `cursor` (at most `max_bytes` of them, at least one if any), waiting up
  //! to `timeout` for one to arrive. Once one is there, it waits on until `not_before` (or the
  //! log closes) for more: a subscriber that sets it to its last write + an interval gets one
  //! batch an interval however fast events come, and each event at once after a quiet spell.
  Batch read_after(std::uint64_t cursor, std::chrono::milliseconds timeout,
                   std::chrono::steady_clock::time_point not_before = {},
                   std::size_t max_bytes = 256 * 1024) const;

  //! Copies of the formatted events after the first `count`.
  std::vector<std::string> events_after(std::uint64_t count) const;

  std::uint64_t size() const;
  bool closed() const;
  //! Waits until the log is closed or `deadline` passes; whether it is closed. Appends do not
  //! wake it.
  bool wait_closed(std::chrono::steady_clock::time_point deadline) const;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable appended_;
  std::vector<std::string> events_; ///< formatted; events_[i] has id i + 1
  std::uint64_t stored_ = 0;        ///< events_[0, stored_) are in the store: they may be sent
  bool closed_ = false;
  //! Closed and every event stored: a subscriber past the last one is done.
  bool complete_locked() const { return closed_ && stored_ >= events_.size(); }
  //! Subscribers waiting for a first new event. An append wakes only them: one that gathers a
  //! batch until its `not_before` is woken by close() alone, so a run appending hundreds of
  //! events a second does not wake every stream hundreds of times.
  mutable int waiting_ = 0;
};

}  // namespace cdnc::server
