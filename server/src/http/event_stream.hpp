#pragma once
// Server-sent event streams of runs and studies (private to cdnc_server):
//
//  - A subscriber reads an EventLog from its own cursor, so a slow or late subscriber loses
//    nothing and never holds up the job or the others; Last-Event-ID resumes it.
//  - Writes are batched (at most one per --event-interval, `done` at once) and an idle stream
//    gets a keep-alive comment.
//  - On the plain transport a stream is written by the StreamLoop (stream_loop.hpp) after its
//    head, without a thread; on the TLS transport it holds one of httplib's pool threads.
//  - Streams and long polls share the --max-streams cap: past it a client gets 503 with
//    Retry-After instead of waiting.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "cdnc/server/server_config.hpp"
#include "jobs/events.hpp"

namespace httplib {
struct Request;
struct Response;
}

namespace cdnc::server {

//! Last-Event-ID (header, or `last_event_id` in the query for a first connection): the last
//! event the client has; 0 when neither is given. ConfigError naming the one given if bad.
std::uint64_t resume_cursor(const httplib::Request& req);

//! Takes one of the --max-streams slots that event streams and long polls share, or answers 503
//! with Retry-After; the caller decrements open_streams when it is done with the slot.
bool take_stream_slot(httplib::Response& res, const ServerConfig& config, std::atomic<int>& open_streams);

//! What keeps a slot that take_stream_slot() took, and `owner`, until it is destroyed.
std::shared_ptr<const void> hold_stream_slot(std::shared_ptr<const void> owner,
                                             std::atomic<int>& open_streams);

//! `?only=status` of an event stream: true for status and done events alone (a cheap way to
//! follow a run's progress and end); ConfigError naming `only` for any other value.
bool status_only(const httplib::Request& req);

//! Serves `log` from after `cursor` as text/event-stream until its last event, or answers 503 with
//! Retry-After past --max-streams. `owner` keeps the log alive while the stream lasts; `name`
//! ("run 3", "study 2") is for the log. `only_status`: status and done events alone (their ids
//! as in the whole stream, so Last-Event-ID resumes either).
void serve_event_log(httplib::Response& res, std::shared_ptr<const void> owner, const EventLog& log,
                     std::string name, std::uint64_t cursor, const ServerConfig& config,
                     std::atomic<int>& open_streams, bool only_status = false);

}  // namespace cdnc::server
