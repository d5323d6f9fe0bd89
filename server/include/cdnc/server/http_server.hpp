#pragma once
// cdnc-server's HTTP side, all that main.cpp needs of it:
//
//  - The REST API and its event streams (server/src/api/), the static files of the web root at
//    `/`, access control and one log line per request (server/src/http/).
//  - Around one RunManager (server/src/jobs/), held through a pointer so that this header needs
//    no private one; the few calls main.cpp makes on it are forwarded.

#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "cdnc/server/server_config.hpp"

namespace httplib {
class Server;
}

namespace cdnc::server {

class MetricsRegistry;
class AccessControl;
class JobStore;
class RunManager;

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
  //! Where the runs and studies are kept ("memory" or the database file).
  std::string store_location() const;
  //! After stop(): waits for the run workers and writes what the store does not have yet.
  void join_runs();
  //! The dashboard's sign-in URL when the server made its own token (a non-loopback bind with
  //! none configured), to be logged once; nothing otherwise.
  std::optional<std::string> sign_in_url() const;

 private:
  ServerConfig config_;
  std::unique_ptr<JobStore> store_;  ///< runs and studies; outlives both managers
  std::unique_ptr<RunManager> runs_;
  std::shared_ptr<MetricsRegistry> metrics_;
  std::atomic<int> open_streams_{0};
  std::shared_ptr<AccessControl> access_;
  bool token_generated_ = false;
  std::unique_ptr<httplib::Server> http_;
};

}  // namespace cdnc::server
