#pragma once
// The REST API and the event streams (private to cdnc_server).

#include <atomic>

#include "cdnc/server/run_manager.hpp"
#include "cdnc/server/server_config.hpp"

namespace httplib {
class Server;
struct Request;
struct Response;
}

namespace cdnc::server {

//! Registers every /api route, then the catch-alls that answer 405 or 404 under /api.
//! `open_streams` counts the event streams being served (it must outlive them).
void install_routes(httplib::Server& http, RunManager& runs, const ServerConfig& config,
                    std::atomic<int>& open_streams);

//! 405 with Allow (204 for OPTIONS) when req's method has no route on a known /api path;
//! false, leaving `res` alone, when the path is unknown or the method is allowed.
bool answer_disallowed_method(const httplib::Request& req, httplib::Response& res);

//! {"error": message, "field": field or null} with this status.
void send_error(httplib::Response& res, int status, const std::string& message,
                const std::string& field = {});

}  // namespace cdnc::server
