// Server-sent event streams of runs and studies (event_stream.hpp): a subscriber's cursor into an
// event log, resumed by Last-Event-ID, batched writes, keep-alive comments, the cap on streams.
#include "http/event_stream.hpp"
#include "http/routing.hpp"
#include "integers.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "http/connection_server.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

namespace cdnc::server {

namespace {

//! A --max-streams slot taken by take_stream_slot(), and the log's owner: both released when the
//! stream ends (the StreamLoop, or httplib on the TLS transport, destroys it).
struct StreamHold {
  StreamHold(std::shared_ptr<const void> o, std::atomic<int>& open) : owner(std::move(o)), open_streams(open) {}
  ~StreamHold() { --open_streams; }
  StreamHold(const StreamHold&) = delete;
  StreamHold& operator=(const StreamHold&) = delete;
  std::shared_ptr<const void> owner;
  std::atomic<int>& open_streams;
};

//! One subscriber with a thread of its own (the TLS transport): its cursor and times.
struct ThreadedStream {
  std::shared_ptr<StreamHold> hold;
  const EventLog& log;
  std::string name;
  std::uint64_t cursor = 0;
  std::chrono::steady_clock::time_point last_write;  ///< of anything, keep-alive comments too
  std::chrono::steady_clock::time_point last_events; ///< of the last batch of events
};

}  // namespace

std::uint64_t resume_cursor(const httplib::Request& req) {
  std::string text;
  std::string field;
  if (req.has_header("Last-Event-ID")) {
    text = req.get_header_value("Last-Event-ID");
    field = "Last-Event-ID";
  } else if (req.has_param("last_event_id")) {
    text = req.get_param_value("last_event_id");
    field = "last_event_id";
  } else {
    return 0;
  }
  const std::optional<std::uint64_t> cursor = parse_unsigned(text);
  if (!cursor) {
    throw ConfigError(field, field + " must be an event id (a non-negative integer), got \"" +
                                 text + "\"");
  }
  return *cursor;
}

bool take_stream_slot(httplib::Response& res, const ServerConfig& config,
                      std::atomic<int>& open_streams) {
  // Past the cap a client is told to come back rather than left waiting.
  if (open_streams.fetch_add(1) < config.max_streams) return true;
  --open_streams;
  res.set_header("Retry-After", std::to_string(kRetryAfterSeconds));
  send_error(res, 503, "too many open event streams and long polls (the limit is " +
                           std::to_string(config.max_streams) + "); retry later");
  return false;
}

bool status_only(const httplib::Request& req) {
  if (!req.has_param("only")) return false;
  const std::string value = req.get_param_value("only");
  if (value != "status") {
    throw ConfigError("only", "only must be \"status\" (the status and done events alone), got \"" +
                                  value + "\"");
  }
  return true;
}

std::shared_ptr<const void> hold_stream_slot(std::shared_ptr<const void> owner,
                                             std::atomic<int>& open_streams) {
  return std::make_shared<StreamHold>(std::move(owner), open_streams);
}

void serve_event_log(httplib::Response& res, std::shared_ptr<const void> owner, const EventLog& log,
                     std::string name, std::uint64_t cursor, const ServerConfig& config,
                     std::atomic<int>& open_streams, bool only_status) {
  if (!take_stream_slot(res, config, open_streams)) return;
  auto hold = std::make_shared<StreamHold>(std::move(owner), open_streams);
  res.set_header("Cache-Control", "no-cache");
  res.set_header("X-Accel-Buffering", "no");
  StreamSpec spec;
  spec.hold = hold;
  spec.log = &log;
  spec.name = name;
  spec.cursor = cursor;
  spec.only_status = only_status;
  spec.event_interval = config.event_interval;
  spec.keep_alive_interval = config.keep_alive_interval;
  // The plain transport: after the head, the StreamLoop writes the stream without a thread.
  if (hand_stream_to_loop(res, spec)) return;

  // The TLS transport (httplib's own loop): the stream holds a pool thread for its life. The
  // provider returns at least every --stream-poll so that httplib can notice stop(); it writes
  // whatever the log holds past this subscriber's cursor, at most once an interval (the `done`
  // event at once), as the StreamLoop does.
  auto state = std::make_shared<ThreadedStream>(ThreadedStream{hold, log, std::move(name), cursor, {}, {}});
  hold.reset();
  spec = {};
  state->last_write = std::chrono::steady_clock::now();
  const auto poll = config.stream_poll;
  const auto keep_alive = config.keep_alive_interval;
  const auto interval = config.event_interval;
  res.set_chunked_content_provider(
      "text/event-stream",
      [state, poll, keep_alive, interval, only_status](std::size_t, httplib::DataSink& sink) {
        auto batch = state->log.read_after(state->cursor, poll, state->last_events + interval,
                                           EventLog::kMaxBatchBytes, only_status);
        const auto now = std::chrono::steady_clock::now();
        // Filtered, a batch may hold nothing to send: the cursor moves past it all the same.
        if (batch.last_id > state->cursor) {
          state->cursor = batch.last_id;
          state->last_events = now;
        }
        if (!batch.text.empty()) {
          if (!sink.write(batch.text.data(), batch.text.size())) return false;
          state->last_write = now;
        } else if (now - state->last_write >= keep_alive) {
          if (!sink.write(kKeepAliveComment.data(), kKeepAliveComment.size())) return false;
          state->last_write = now;
        }
        if (batch.finished) sink.done();
        return true;
      },
      [state](bool success) {
        spdlog::debug("{}: subscriber left at event {} ({})", state->name, state->cursor,
                      success ? "stream complete" : "disconnected");
      });
}

}  // namespace cdnc::server
