// HTTPS through cpp-httplib's OpenSSL server (tls_transport.hpp).
#include "http/tls_transport.hpp"

#include <httplib.h>
#include <openssl/ssl.h>
#include <sys/socket.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <stdexcept>

namespace cdnc::server {

namespace {

//! The TLS connection that httplib serves on this thread: httplib runs a connection's handshake
//! and all its requests on one pool thread, and the handshake callback records it here.
thread_local SSL* current_connection = nullptr;

void remember_connection(const SSL* ssl, int where, int /*ret*/) {
  if ((where & SSL_CB_HANDSHAKE_DONE) != 0) current_connection = const_cast<SSL*>(ssl);
}

}  // namespace

std::unique_ptr<httplib::Server> make_tls_transport(const ServerConfig& config) {
  auto https = std::make_unique<httplib::SSLServer>(config.tls_cert.c_str(), config.tls_key.c_str());
  if (!https->is_valid()) {
    throw std::invalid_argument("cannot serve HTTPS with --tls-cert " + config.tls_cert + " and --tls-key " +
                                config.tls_key + ": not a readable PEM certificate and matching key");
  }
  // The library's own pool: a thread a connection, an event stream included.
  const auto threads = static_cast<std::size_t>(config.http_threads) +
                       static_cast<std::size_t>(std::min(config.max_streams, kMaxTlsStreamThreads));
  https->new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  https->set_read_timeout(std::chrono::duration_cast<std::chrono::seconds>(config.read_timeout).count(), 0);
  https->set_write_timeout(std::chrono::duration_cast<std::chrono::seconds>(config.write_timeout).count(), 0);
  https->set_keep_alive_timeout(std::chrono::duration_cast<std::chrono::seconds>(config.keep_alive_timeout).count());
  // Forward secrecy only: TLS 1.2 with ECDHE key exchange and AEAD ciphers, or TLS 1.3.
  SSL_CTX* context = https->ssl_context();
  SSL_CTX_set_min_proto_version(context, TLS1_2_VERSION);
  if (SSL_CTX_set_cipher_list(context, "ECDHE+AESGCM:ECDHE+CHACHA20") != 1) {
    throw std::invalid_argument("cannot restrict TLS 1.2 to ECDHE cipher suites");
  }
  SSL_CTX_set_info_callback(context, remember_connection);
  return https;
}

void end_tls_connection_after_response() {
  SSL* ssl = current_connection;
  if (ssl == nullptr) return;
  // Called once the response is out (httplib checks that the socket is still readable-alive
  // before it writes, so nothing may be shut before). httplib reads a request head a byte at a
  // time, so the rest of the TLS record that carried it (a body, a second request) waits
  // decrypted inside OpenSSL: drop it. Then OpenSSL is told the peer has finished sending, so
  // no later record is decrypted either, and the socket is shut for reading, so that the
  // library's keep-alive wait wakes at once, reads the end of the connection and closes it.
  std::array<char, 4096> discard{};
  while (SSL_pending(ssl) > 0) {
    const int size = std::min(SSL_pending(ssl), static_cast<int>(discard.size()));
    if (SSL_read(ssl, discard.data(), size) <= 0) break;
  }
  SSL_set_shutdown(ssl, SSL_get_shutdown(ssl) | SSL_RECEIVED_SHUTDOWN);
  ::shutdown(SSL_get_fd(ssl), SHUT_RD);
}

}  // namespace cdnc::server
