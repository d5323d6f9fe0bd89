// The event logs of runs and studies (events.hpp): SSE formatting, cursors and the closing events.
#include "jobs/events.hpp"

#include <algorithm>

namespace cdnc::server {

const char* to_string(EventType type) {
  switch (type) {
    case EventType::sample: return "sample";
    case EventType::iteration: return "iteration";
    case EventType::swarm: return "swarm";
    case EventType::status: return "status";
    case EventType::done: return "done";
    case EventType::trial: return "trial";
    case EventType::plan: return "plan";
    case EventType::prediction: return "prediction";
  }
  return "unknown";
}

std::string format_event(std::uint64_t id, EventType type, std::string_view data) {
  std::string text;
  text.reserve(data.size() + 48);
  text += "id: ";
  text += std::to_string(id);
  text += "\nevent: ";
  text += to_string(type);
  text += "\ndata: ";
  text += data;
  text += "\n\n";
  return text;
}

std::string status_events(std::string_view text) {
  std::string kept;
  for (std::size_t start = 0; start < text.size();) {
    const std::size_t end = std::min(text.find("\n\n", start), text.size() - 2) + 2;
    const std::string_view event = text.substr(start, end - start);
    // "id: N\nevent: TYPE\ndata: …": data is one line, so the type line is unambiguous.
    if (event.find("\nevent: status\n") != std::string_view::npos ||
        event.find("\nevent: done\n") != std::string_view::npos) {
      kept += event;
    }
    start = end;
  }
  return kept;
}

std::uint64_t EventLog::append(EventType type, std::string_view data) {
  // Subscribers are woken by mark_stored, when the event may be sent.
  std::lock_guard lock(mutex_);
  if (closed_) return 0;
  const std::uint64_t id = events_.size() + 1;
  events_.push_back(format_event(id, type, data));
  return id;
}

void EventLog::mark_stored(std::uint64_t count) {
  bool wake = false;
  {
    std::lock_guard lock(mutex_);
    count = std::min<std::uint64_t>(count, events_.size());
    if (count <= stored_) return;
    stored_ = count;
    wake = waiting_ > 0 || complete_locked();
  }
  if (wake) appended_.notify_all();
}

bool EventLog::close(std::string_view status_data, std::string_view done_data) {
  {
    std::lock_guard lock(mutex_);
    if (closed_) return false;
    events_.push_back(format_event(events_.size() + 1, EventType::status, status_data));
    events_.push_back(format_event(events_.size() + 1, EventType::done, done_data));
    closed_ = true;
  }
  appended_.notify_all();  // wait_closed; subscribers wait on for mark_stored
  return true;
}

EventLog::Batch EventLog::read_after(std::uint64_t cursor, std::chrono::milliseconds timeout,
                                     std::chrono::steady_clock::time_point not_before,
                                     std::size_t max_bytes) const {
  std::unique_lock lock(mutex_);
  const auto news = [&] { return complete_locked() || stored_ > cursor; };
  if (!news()) {
    ++waiting_;
    appended_.wait_for(lock, timeout, news);
    --waiting_;
  }
  if (!complete_locked() && stored_ > cursor) {
    appended_.wait_until(lock, not_before, [&] { return complete_locked(); });
  }
  Batch batch;
  batch.last_id = cursor;
  if (complete_locked() && cursor >= events_.size() && !events_.empty()) {
    // Resumed at or after the last id (a client that saw the done event, or ids of a server
    // that crashed before storing them): the done event again, and the stream ends.
    batch.text = events_.back();
    batch.finished = true;
    return batch;
  }
  while (batch.last_id < stored_ && (batch.text.empty() || batch.text.size() < max_bytes)) {
    batch.text += events_[batch.last_id];
    ++batch.last_id;
  }
  batch.finished = complete_locked() && batch.last_id >= events_.size();
  return batch;
}

EventLog::EventLog(std::vector<std::string> events)
    : events_(std::move(events)), stored_(events_.size()), closed_(true) {}

std::vector<std::string> EventLog::events_after(std::uint64_t count) const {
  std::lock_guard lock(mutex_);
  if (count >= events_.size()) return {};
  return {events_.begin() + static_cast<std::ptrdiff_t>(count), events_.end()};
}

std::uint64_t EventLog::size() const {
  std::lock_guard lock(mutex_);
  return events_.size();
}

bool EventLog::wait_closed(std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mutex_);
  return appended_.wait_until(lock, deadline, [&] { return closed_; });
}

bool EventLog::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

}  // namespace cdnc::server
