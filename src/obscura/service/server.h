#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "obscura/localization/localizer.h"
#include "obscura/service/limits.h"

namespace obscura {

struct ServerOptions {
  std::string bind_address = "127.0.0.1";
  int port = 8080;  // 0: any free port (bind() tells which)
  // Workers, each answering one connection at a time: the localizations run at once.
  int threads = 4;
  // Connections that may wait for a worker; beyond that the server answers 503.
  int queue_capacity = 16;
  RequestLimits limits;
  std::string api_key;       // required on /v1/* when not empty
  // PEM files: serve https (both or neither).
  std::filesystem::path tls_certificate, tls_private_key;
  LocalizeOptions localize;  // what a request does not set itself

  void check() const;
};

// The localization service over one read-only map (see README "Service"). The map is
// loaded once; a request touches only its own state, so any number of replicas can
// serve the same map file behind a load balancer.
//
//   POST /v1/localize   multipart: obfuscated image + query JSON (+ global descriptor)
//   GET  /v1/map        scheme and conventions a client must follow
//   GET  /v1/map/vocabulary   the VLAD vocabulary (client-side descriptors)
//   GET  /healthz       "ok"
//   GET  /metrics       Prometheus text
//
// The server never sees an original photo: queries not in the map's scheme are refused
// (422) before any processing.
class LocalizationServer {
 public:
  LocalizationServer(const std::filesystem::path& map_path, const LocalizerSetup& setup, const ServerOptions& options);
  ~LocalizationServer();
  LocalizationServer(const LocalizationServer&) = delete;
  LocalizationServer& operator=(const LocalizationServer&) = delete;

  // Binds the listening socket; returns the port. Throws naming the address when it
  // cannot.
  int bind();
  // Accepts connections until stop(); returns once every accepted request is answered.
  void serve();
  // Stops accepting. Safe from any thread (a signal-handling one), also before serve().
  void stop();

  const Localizer& localizer() const;
  std::string metrics_text() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace obscura
