#pragma once
// HTTPS through cpp-httplib's own OpenSSL server (private to cdnc_server). The plain transport is
// the server's own connection front (connection_server.hpp); TLS keeps the library's loop, a
// thread a connection, and this file mends the one thing that loop cannot do by itself.
//
// httplib 0.11.4 decides whether to keep a TLS connection open from the request's headers before
// any handler runs, so a handler that refuses a request cannot close it: the request's unread
// body would be parsed as the next request. A refused request here ends its connection instead
// (end_tls_connection_after_response).

#include <memory>

#include "cdnc/server/server_config.hpp"

namespace httplib {
class Server;
}

namespace cdnc::server {

//! An httplib::SSLServer for --tls-cert / --tls-key: TLS 1.2 with forward secrecy or TLS 1.3,
//! --http-threads plus min(--max-streams, kMaxTlsStreamThreads (server_config.hpp)) threads, the configured timeouts.
//! std::invalid_argument naming the flags when the certificate or key cannot be used.
std::unique_ptr<httplib::Server> make_tls_transport(const ServerConfig& config);

//! On a TLS connection being served on this thread, once its response is out (from httplib's
//! logger): the connection ends. What the client sent beyond the request's head (a refused request's body, a
//! pipelined request) is discarded, never parsed. Does nothing on the plain transport.
void end_tls_connection_after_response();

}  // namespace cdnc::server
