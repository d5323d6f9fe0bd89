#pragma once
// cdnc-server's HTTP side: the REST API and event streams of routes.cpp, the static files of
// the web root at `/`, one log line per request, around one RunManager.

#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "cdnc/server/run_manager.hpp"
#include "cdnc/server/server_config.hpp"

namespace httplib {
class Server;
}

namespace cdnc::server {

class MetricsRegistry;
class AccessControl;

//! The web root used when ServerConfig::web_root is empty: ../share/cdnc/web from the
//! executable (the installed layout, mirrored in the build tree).
std::string default_web_root();

//! The version /api/health reports (the CMake project's).
const char* version();

class HttpServer {
 public:
  //! Opens the run store of config.data_dir; throws StoreError (naming the path) if it is
  //! damaged or cannot be written.
  explicit HttpServer(const ServerConfig& config);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  //! Binds host:port (port 0: any free port). Returns the bound port; throws
  //! std::runtime_error if the address cannot be bound.
  int bind();
  //! Serves until stop(); false if the server could not listen.
  bool listen();
  //! Cancels every run and study, lets the open event streams send their last events (for at most
  //! 300 ms), ends them and makes listen() return. Any thread.
  void stop();
  //! Event streams being served.
  int open_streams() const { return open_streams_.load(); }

  bool is_running() const;
  const ServerConfig& config() const { return config_; }
  RunManager& runs() { return runs_; }
  //! The dashboard's sign-in URL when the server made its own token (a non-loopback bind with
  //! none configured), to be logged once; nothing otherwise.
  std::optional<std::string> sign_in_url() const;

 private:
  ServerConfig config_;
  RunManager runs_;
  std::shared_ptr<MetricsRegistry> metrics_;
  std::atomic<int> open_streams_{0};
  std::shared_ptr<AccessControl> access_;
  bool token_generated_ = false;
  std::unique_ptr<httplib::Server> http_;
};

}  // namespace cdnc::server
