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

namespace {

//! "id: N\nevent: TYPE\ndata: …": data is one line, so the type line is unambiguous.
bool is_status_event(std::string_view event) {
  return event.find("\nevent: status\n") != std::string_view::npos ||
         event.find("\nevent: done\n") != std::string_view::npos;
}

}  // namespace

std::string status_events(std::string_view text) {
  std::string kept;
  for (std::size_t start = 0; start < text.size();) {
    const std::size_t end = std::min(text.find("\n\n", start), text.size() - 2) + 2;
    const std::string_view event = text.substr(start, end - start);
    if (is_status_event(event)) kept += event;
    start = end;
  }
  return kept;
}

std::uint64_t EventLog::append(EventType type, std::string_view data) {
  // Subscribers are woken by mark_stored, when the event may be sent.
  std::lock_guard lock(mutex_);
  if (closed_) return 0;
  const std::uint64_t id = events_.size() + 1;
  events_.push_back({std::make_shared<const std::string>(format_event(id, type, data)),
                     type == EventType::status || type == EventType::done});
  return id;
}

void EventLog::wake_locked() const {
  for (const auto& [token, wake] : wakes_) wake();
}

void EventLog::mark_stored(std::uint64_t count) {
  bool wake_threads = false;
  bool complete = false;
  {
    std::lock_guard lock(mutex_);
    count = std::min<std::uint64_t>(count, events_.size());
    if (count <= stored_) return;
    stored_ = count;
    wake_threads = waiting_ > 0;
    complete = complete_locked();
    wake_locked();
  }
  if (wake_threads) stored_cv_.notify_all();
  if (complete) ended_cv_.notify_all();
}

bool EventLog::close(std::string_view status_data, std::string_view done_data) {
  {
    std::lock_guard lock(mutex_);
    if (closed_) return false;
    const std::uint64_t id = events_.size() + 1;
    events_.push_back({std::make_shared<const std::string>(format_event(id, EventType::status, status_data)), true});
    events_.push_back({std::make_shared<const std::string>(format_event(id + 1, EventType::done, done_data)), true});
    closed_ = true;
    // Streams wait on for mark_stored to send the closing events; a long poll answers now.
    wake_locked();
  }
  ended_cv_.notify_all();  // wait_closed; batching subscribers see the close
  return true;
}

EventLog::Chunks EventLog::take_locked(std::uint64_t cursor, std::size_t max_bytes,
                                       bool only_status) const {
  Chunks chunks;
  chunks.last_id = cursor;
  if (complete_locked() && cursor >= events_.size() && !events_.empty()) {
    // Resumed at or after the last id (a client that saw the done event, or ids of a server
    // that crashed before storing them): the done event again, and the stream ends.
    chunks.events.push_back(events_.back().text);
    chunks.finished = true;
    return chunks;
  }
  std::size_t bytes = 0;
  while (chunks.last_id < stored_ && (chunks.events.empty() || bytes < max_bytes)) {
    const Entry& entry = events_[chunks.last_id];
    ++chunks.last_id;
    if (only_status && !entry.status) continue;
    bytes += entry.text->size();
    chunks.events.push_back(entry.text);
  }
  chunks.finished = complete_locked() && chunks.last_id >= events_.size();
  return chunks;
}

EventLog::Chunks EventLog::take_after(std::uint64_t cursor, std::size_t max_bytes,
                                      bool only_status) const {
  std::lock_guard lock(mutex_);
  return take_locked(cursor, max_bytes, only_status);
}

EventLog::News EventLog::news(std::uint64_t cursor) const {
  std::lock_guard lock(mutex_);
  return {stored_ > cursor, complete_locked()};
}

std::uint64_t EventLog::subscribe(Wake wake) const {
  std::lock_guard lock(mutex_);
  const std::uint64_t token = next_token_++;
  wakes_.emplace(token, std::move(wake));
  return token;
}

void EventLog::unsubscribe(std::uint64_t token) const {
  std::lock_guard lock(mutex_);
  wakes_.erase(token);
}

std::size_t EventLog::subscribers() const {
  std::lock_guard lock(mutex_);
  return wakes_.size();
}

EventLog::Batch EventLog::read_after(std::uint64_t cursor, std::chrono::milliseconds timeout,
                                     std::chrono::steady_clock::time_point not_before,
                                     std::size_t max_bytes, bool only_status) const {
  Chunks chunks;
  {
    std::unique_lock lock(mutex_);
    const auto news = [&] { return complete_locked() || stored_ > cursor; };
    if (!news()) {
      ++waiting_;
      stored_cv_.wait_for(lock, timeout, news);
      --waiting_;
    }
    if (!complete_locked() && stored_ > cursor) {
      ended_cv_.wait_until(lock, not_before, [&] { return complete_locked(); });
    }
    chunks = take_locked(cursor, max_bytes, only_status);
  }
  // Joined outside the lock: the texts are shared, the log's appends go on meanwhile.
  Batch batch;
  batch.last_id = chunks.last_id;
  batch.finished = chunks.finished;
  for (const auto& text : chunks.events) batch.text += *text;
  return batch;
}

EventLog::EventLog(std::vector<std::string> events) : closed_(true) {
  events_.reserve(events.size());
  for (auto& text : events) {
    const bool status = is_status_event(text);
    events_.push_back({std::make_shared<const std::string>(std::move(text)), status});
  }
  stored_ = events_.size();
}

std::vector<std::string> EventLog::events_after(std::uint64_t count) const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> copies;
  for (std::uint64_t i = count; i < events_.size(); ++i) copies.push_back(*events_[i].text);
  return copies;
}

std::uint64_t EventLog::size() const {
  std::lock_guard lock(mutex_);
  return events_.size();
}

bool EventLog::wait_closed(std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mutex_);
  return ended_cv_.wait_until(lock, deadline, [&] { return closed_; });
}

bool EventLog::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

}  // namespace cdnc::server
