// obscura serve: the localization service over one read-only map.

#include <pthread.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <thread>

#include "commands.h"
#include "localize_options.h"
#include "obscura/service/api_key.h"
#include "obscura/service/server.h"
#include "obscura/util/resources.h"

namespace obscura::cli {
namespace {

struct ServeArgs {
  std::string map, api_key_file;
  ServerOptions server;
  LocalizeArgs localize;
};

// SIGTERM and SIGINT are blocked in every thread (workers inherit the mask) and taken
// by one thread with sigtimedwait, which may then call ordinary code: stop the server.
class ShutdownSignals {
 public:
  ShutdownSignals() {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGTERM);
    sigaddset(&signals_, SIGINT);
    pthread_sigmask(SIG_BLOCK, &signals_, nullptr);
  }
  ~ShutdownSignals() { stop_waiting(); }

  void stop_waiting() {
    done_ = true;
    if (thread_.joinable()) thread_.join();
  }

  void on_signal(std::function<void(int)> handler) {
    thread_ = std::thread([this, handler = std::move(handler)] {
      const timespec poll{0, 200'000'000};
      while (!done_) {
        const int signal = sigtimedwait(&signals_, nullptr, &poll);
        if (signal > 0) {
          handler(signal);
          return;
        }
      }
    });
  }

 private:
  sigset_t signals_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

}  // namespace

void add_serve_command(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* command = app.add_subcommand(
      "serve",
      "Serve localization over HTTP from one read-only map: POST /v1/localize takes an image already obfuscated with "
      "the map's scheme (obscura client localize makes one) and returns the pose; GET /v1/map, /healthz, /metrics. "
      "Photos not in the map's scheme are refused (422); the server never obfuscates. SIGTERM or SIGINT: stop "
      "accepting, finish the requests in flight, exit 0.");
  ServerOptions& s = args->server;
  command->add_option("--map", args->map, "Map file (obscura map build)")->required();
  command->add_option("--port", s.port, "TCP port (0: any free port, printed at start)")->capture_default_str();
  command->add_option("--bind", s.bind_address, "Address to listen on (0.0.0.0: every interface)")
      ->capture_default_str();
  command->add_option("--threads", s.threads, "Requests localized at once (workers)")->capture_default_str();
  command->add_option("--query-threads", args->localize.options.threads,
                      "Threads each request's localization uses; workers x query threads near the cores "
                      "(see README, Deployment)")
      ->capture_default_str();
  command->add_option("--queue", s.queue_capacity, "Requests that may wait for a worker; more get 503")
      ->capture_default_str();
  command->add_option("--api-key-file", args->api_key_file,
                      "File whose first line is the API key /v1/* requests must send (Authorization: Bearer KEY)");
  command->add_option("--max-request-bytes", s.limits.max_request_bytes, "Largest request body (413 above)")
      ->capture_default_str();
  command->add_option("--max-pixels", s.limits.max_pixels,
                      "Largest query image, checked from its header before decoding (413 above)")
      ->capture_default_str();
  command->add_option("--max-top-k", s.limits.max_top_k, "Largest top_k a request may ask for")
      ->capture_default_str();
  command->add_option("--max-jpeg-scans", s.limits.max_jpeg_scans,
                      "Most progressive scans a JPEG query may hold (each costs a pass over the image)")
      ->capture_default_str();
  command->add_option("--read-timeout", s.limits.read_timeout_s,
                      "Seconds a client may take to send its whole request, head and body (408 after)")
      ->capture_default_str();
  command->add_option("--write-timeout", s.limits.write_timeout_s, "Seconds a client may take to receive the answer")
      ->capture_default_str();
  command->add_option("--tls-cert", s.tls_certificate, "PEM certificate chain: serve https (with --tls-key)");
  command->add_option("--tls-key", s.tls_private_key, "PEM private key of --tls-cert");
  add_localize_options(command, &args->localize);
  command->callback([args, &global] {
    ShutdownSignals signals;  // before any thread starts
    ServerOptions options = args->server;
    options.localize = localize_options_from(args->localize);
    if (!args->api_key_file.empty()) options.api_key = read_api_key_file(args->api_key_file);
    options.check();
    LocalizerSetup setup;
    setup.models_dir = models_dir(global.models_dir);
    LocalizationServer server(args->map, setup, options);
    const int port = server.bind();
    std::printf("obscura serve: listening on %s://%s:%d (%zu references, scheme %s, %d threads, queue %d%s)\n",
                options.tls_certificate.empty() ? "http" : "https", options.bind_address.c_str(), port, server.localizer().num_references(),
                server.localizer().query_scheme().to_string().c_str(), options.threads, options.queue_capacity,
                options.api_key.empty() ? "" : ", API key required");
    std::fflush(stdout);
    signals.on_signal([&server, quiet = global.quiet](int signal) {
      if (!quiet) {
        std::fprintf(stderr, "obscura serve: %s, finishing the requests in flight\n",
                     signal == SIGTERM ? "SIGTERM" : "SIGINT");
      }
      server.stop();
    });
    server.serve();
    signals.stop_waiting();
    if (!global.quiet) std::fprintf(stderr, "obscura serve: stopped\n");
  });
}

}  // namespace obscura::cli
