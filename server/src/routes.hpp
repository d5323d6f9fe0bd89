#pragma once
// The REST API and the event streams (private to cdnc_server).

#include <atomic>
#include <functional>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include "cdnc/server/run_manager.hpp"
#include "cdnc/server/server_config.hpp"

namespace httplib {
class Server;
struct Request;
struct Response;
}

namespace cdnc::server {

//! The API's paths and the methods each takes, filled in as the handlers are registered, so
//! that a 405 and its Allow header always agree with the routes themselves.
class ApiRoutes {
 public:
  using Handler = std::function<void(const httplib::Request&, httplib::Response&)>;

  //! Registers `handler` for `method` (GET, POST or DELETE) on the regex `pattern`.
  void add(httplib::Server& http, const std::string& method, const std::string& pattern, Handler handler);

  //! 405 with Allow (204 for OPTIONS) when req's method has no route on a known path; false,
  //! leaving `res` alone, when the path is unknown or the method is allowed.
  bool answer_disallowed_method(const httplib::Request& req, httplib::Response& res) const;

 private:
  struct Path {
    std::string source;
    std::regex pattern;
    std::vector<std::string> methods;
    std::string allow;  ///< the Allow header: "GET, DELETE"
  };
  std::vector<Path> paths_;
};

//! Registers every /api route, then the catch-alls that answer 405 or 404 under /api.
//! `open_streams` counts the event streams being served (it must outlive them).
std::shared_ptr<const ApiRoutes> install_routes(httplib::Server& http, RunManager& runs,
                                                const ServerConfig& config,
                                                std::atomic<int>& open_streams);

//! The whole message of a 500: what went wrong goes to the log, not to the client.
inline constexpr const char* kInternalErrorMessage = "internal error (the server log has the details)";

//! {"error": message, "field": field or null} with this status. Bytes of `message` or `field`
//! that are not UTF-8 are replaced by U+FFFD, so the document is always valid JSON.
void send_error(httplib::Response& res, int status, const std::string& message,
                const std::string& field = {});

}  // namespace cdnc::server
