#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>

#include <httplib.h>
#include <openssl/ssl.h>

#include "obscura/service/connection_stream.h"
#include "obscura/service/lingering_closer.h"

namespace obscura {

// A TLS server context from a PEM certificate chain and private key; throws naming the
// file that cannot be used.
std::shared_ptr<SSL_CTX> make_tls_server_context(const std::filesystem::path& certificate,
                                                 const std::filesystem::path& private_key);

// cpp-httplib's server with the accounting a public port needs. httplib accepts on one
// thread and gives each connection to a worker that reads it with a per-read timeout
// only; here each connection is read through a ConnectionStream (a deadline for the
// whole request, bounded head and body), one request per connection, and:
//   - `workers` connections are answered at once and `queue_capacity` more may wait;
//     any other connection is answered 503 by the accepting thread at once, without
//     reading it, so slow or idle clients can fill the workers only until their
//     deadline and never keep the others from an answer;
//   - answered connections close through a LingeringCloser, so a client still sending
//     reads its answer instead of a reset;
//   - the port is bound without SO_REUSEPORT: a second server on it fails.
// With a TLS context, connections are TLS (a connection shed while full is closed, as
// no answer can be sent before a handshake).
class GuardedHttpServer : public httplib::Server {
 public:
  GuardedHttpServer(int workers, size_t queue_capacity, const ConnectionBudget& budget,
                    std::shared_ptr<SSL_CTX> tls);
  ~GuardedHttpServer() override;

  // Returns the port (`port` 0: any free one). Throws "port in use" when another socket
  // holds it.
  int bind(const std::string& host, int port);

  // The body of the 503 a shed connection gets.
  void set_overload_answer(std::string json);
  // The connection the calling thread answers now, or null outside a handler.
  static const ConnectionStream* current_connection();

 private:
  bool process_and_close_socket(::socket_t sock) override;
  void shed(int socket);

  ConnectionBudget budget_;
  std::shared_ptr<SSL_CTX> tls_;
  std::string overload_answer_;
  LingeringCloser closer_;
};

// "HTTP/1.1 STATUS REASON" with a JSON body and Connection: close.
std::string json_http_response(int status, const std::string& json);

}  // namespace obscura
