// ServerConfig's "0 = automatic" fields filled in (server_config.hpp).
#include "cdnc/server/server_config.hpp"

#include <algorithm>
#include <thread>

namespace cdnc::server {

int hardware_cores() {
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

ServerConfig resolved(ServerConfig config) {
  if (config.max_concurrent_runs <= 0) config.max_concurrent_runs = hardware_cores();
  if (config.tuning_threads <= 0) config.tuning_threads = hardware_cores();
  config.http_threads = std::max(config.http_threads, 8);
  return config;
}

}  // namespace cdnc::server
