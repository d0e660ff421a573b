#include "obscura/service/server.h"

#include <atomic>
#include <chrono>
#include <thread>

#include <httplib.h>

#include "obscura/localization/localization_json.h"
#include "obscura/map/map_config.h"
#include "obscura/map/map_database.h"
#include "obscura/service/api_key.h"
#include "obscura/service/metrics.h"
#include "obscura/service/privacy_guard.h"
#include "obscura/service/request_parsing.h"
#include "obscura/service/service_error.h"
#include "obscura/service/work_queue.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

// Set while the overflow thread runs a connection no worker could take: every request
// on it is answered 503 without further work.
thread_local bool t_shedding = false;

// cpp-httplib's task queue, bounded: connections beyond the workers and the queue go to
// one overflow thread that only answers 503. httplib hands over a closure that owns the
// socket, so a refused connection must still be run (to answer and close it).
class BoundedTaskQueue : public httplib::TaskQueue {
 public:
  BoundedTaskQueue(int workers, size_t capacity) : work_(workers, capacity), overflow_(1, kOverflowCapacity) {}

  void enqueue(std::function<void()> fn) override {
    if (work_.try_push(fn)) return;
    std::function<void()> shed = [fn = std::move(fn)] {
      t_shedding = true;
      fn();
      t_shedding = false;
    };
    // Even the overflow thread is behind: answer from the accepting thread, which also
    // slows accepting down.
    if (!overflow_.try_push(shed)) shed();
  }

  void shutdown() override {
    work_.shutdown();
    overflow_.shutdown();
  }

 private:
  static constexpr size_t kOverflowCapacity = 256;
  BoundedWorkQueue work_;
  BoundedWorkQueue overflow_;
};

std::string endpoint_label(const std::string& path) {
  for (const char* known : {"/v1/localize", "/v1/map", "/v1/map/vocabulary", "/healthz", "/metrics"}) {
    if (path == known) return known;
  }
  return "other";
}

std::vector<std::string> accepted_formats(QueryForm form) {
  switch (form) {
    case QueryForm::kTwoValued: return {"bilevel-png", "pbm-zst"};
    case QueryForm::kPiecewiseConstant: return {"png"};
    case QueryForm::kUnconstrained: return {"jpg", "png"};
  }
  return {};
}

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

void ServerOptions::check() const {
  if (bind_address.empty()) fail("--bind must not be empty");
  if (port < 0 || port > 65535) fail("--port {}: expected 0..65535 (0: any free port)", port);
  if (threads < 1 || threads > 1024) fail("--threads {}: expected 1..1024", threads);
  if (queue_capacity < 0) fail("--queue {}: expected 0 or more", queue_capacity);
  limits.check();
  localize.check();
}

struct LocalizationServer::Impl {
  ServerOptions options;
  fs::path map_path;
  Localizer localizer;
  QueryForm form;
  std::string scheme_name;
  std::optional<std::string> vocabulary;
  nlohmann::json map_json;
  ServiceMetrics metrics;
  httplib::Server http;
  std::atomic<bool> stopping{false};
  bool bound = false;

  Impl(const fs::path& map, const LocalizerSetup& setup, const ServerOptions& server_options)
      : options(server_options), map_path(map), localizer(map, setup) {}

  // Error messages come from the library, which names files; a client learns none.
  std::string scrubbed(std::string message) const {
    constexpr std::string_view kReplacement = "the map";
    for (const std::string& path : {fs::absolute(map_path).string(), map_path.string()}) {
      // A bare file name ("scene.obscura") names nothing on the server and may be a common word.
      if (path.find('/') == std::string::npos) continue;
      for (size_t at = message.find(path); at != std::string::npos; at = message.find(path, at + kReplacement.size())) {
        message.replace(at, path.size(), kReplacement);
      }
    }
    return message;
  }

  void send_error(httplib::Response& res, ServiceErrorType type, const std::string& message) {
    res.status = http_status(type);
    res.set_content(error_json(type, scrubbed(message)).dump(), "application/json");
    if (type == ServiceErrorType::kOverloaded) res.set_header("Retry-After", "1");
    if (type == ServiceErrorType::kUnauthorized) res.set_header("WWW-Authenticate", "Bearer");
  }

  // Every handler runs through here: load shedding, the API key, typed errors.
  void guarded(const httplib::Request& req, httplib::Response& res, bool needs_key,
               const std::function<void(const httplib::Request&, httplib::Response&)>& handler) {
    try {
      if (t_shedding) {
        throw ServiceError(ServiceErrorType::kOverloaded,
                           fmt::format("all {} workers are busy and {} requests wait; retry later", options.threads,
                                       options.queue_capacity));
      }
      if (needs_key && !options.api_key.empty()) {
        const std::optional<std::string> key =
            presented_api_key(req.get_header_value("Authorization"), req.get_header_value("X-API-Key"));
        if (!key) {
          throw ServiceError(ServiceErrorType::kUnauthorized,
                             "missing API key (send \"Authorization: Bearer KEY\" or \"X-API-Key: KEY\")");
        }
        if (!constant_time_equals(*key, options.api_key)) {
          throw ServiceError(ServiceErrorType::kUnauthorized, "wrong API key");
        }
      }
      handler(req, res);
    } catch (const ServiceError& e) {
      send_error(res, e.type(), e.what());
    } catch (const Error& e) {
      // The localizer refuses bad input (e.g. a camera that does not fit the image).
      send_error(res, ServiceErrorType::kBadRequest, e.what());
    } catch (const std::exception&) {
      send_error(res, ServiceErrorType::kInternal, "internal error");
    }
  }

  void localize(const httplib::Request& req, httplib::Response& res) {
    const auto start = std::chrono::steady_clock::now();
    if (!req.is_multipart_form_data()) {
      throw ServiceError(ServiceErrorType::kUnsupportedMediaType,
                         "expected Content-Type multipart/form-data with fields image, query (, global_descriptor)");
    }
    RequestParts parts;
    for (const auto& [field, file] : req.files) {
      if (!parts.emplace(field, RequestPart{file.content, file.content_type, file.filename}).second) {
        throw ServiceError(ServiceErrorType::kBadRequest, fmt::format("form field \"{}\" given twice", field));
      }
    }
    const LocalizeRequest request = parse_localize_request(parts, options.localize, options.limits);
    const cv::Mat image = decode_query_image(request.image, options.limits);
    const double decode_ms = elapsed_ms(start);
    check_query_in_scheme(image, form, scheme_name);
    const double guard_ms = elapsed_ms(start) - decode_ms;

    metrics.add_in_flight(1);
    struct InFlight {
      ServiceMetrics& metrics;
      ~InFlight() { metrics.add_in_flight(-1); }
    } in_flight{metrics};
    QueryInput query;
    query.name = request.name;
    query.image = image;
    query.already_obfuscated = true;
    query.camera = request.camera;
    query.global_descriptor = request.global_descriptor;
    const LocalizationResult result = localizer.localize(query, request.options);

    nlohmann::json json = localization_result_to_json(result);
    json["name"] = request.name;
    json["solver"] = pose_solver_name(request.options.solver);
    json["timings_ms"]["decode"] = decode_ms;
    json["timings_ms"]["privacy_guard"] = guard_ms;
    json["timings_ms"]["request"] = elapsed_ms(start);
    metrics.record_localization(result.localized, elapsed_ms(start) / 1000.0);
    res.set_content(json.dump(), "application/json");
  }

  void install_routes() {
    http.new_task_queue = [this] {
      return new BoundedTaskQueue(options.threads, static_cast<size_t>(options.queue_capacity));
    };
    http.set_payload_max_length(options.limits.max_request_bytes);
    http.set_read_timeout(options.limits.read_timeout_s);
    http.set_write_timeout(options.limits.write_timeout_s);
    // One request per connection: an idle client never holds a worker, and the queue
    // bound counts requests.
    http.set_keep_alive_max_count(1);
    http.set_keep_alive_timeout(options.limits.read_timeout_s);

    auto route = [this](bool needs_key, auto handler) {
      return [this, needs_key, handler](const httplib::Request& req, httplib::Response& res) {
        guarded(req, res, needs_key, handler);
      };
    };
    http.Post("/v1/localize", route(true, [this](const httplib::Request& req, httplib::Response& res) {
                localize(req, res);
              }));
    http.Get("/v1/map", route(true, [this](const httplib::Request&, httplib::Response& res) {
               res.set_content(map_json.dump(2), "application/json");
             }));
    http.Get("/v1/map/vocabulary", route(true, [this](const httplib::Request&, httplib::Response& res) {
               if (!vocabulary) throw ServiceError(ServiceErrorType::kNotFound, "this map has no VLAD vocabulary");
               res.set_content(*vocabulary, "application/octet-stream");
             }));
    http.Get("/healthz", route(false, [](const httplib::Request&, httplib::Response& res) {
               res.set_content("ok\n", "text/plain");
             }));
    http.Get("/metrics", route(false, [this](const httplib::Request&, httplib::Response& res) {
               res.set_content(metrics.prometheus_text(), "text/plain; version=0.0.4");
             }));
    // Errors httplib answers itself (a truncated multipart body, an oversized request,
    // an unknown path) get the same JSON body as ours.
    http.set_error_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (!res.body.empty()) return;
      const ServiceErrorType type = error_type_for_status(res.status);
      std::string message = fmt::format("HTTP {}", res.status);
      if (res.status == 400) message = "malformed request (e.g. a truncated or malformed multipart body)";
      if (res.status == 404 || res.status == 405) message = fmt::format("no endpoint {} {}", req.method, req.path);
      if (res.status == 413) {
        message = fmt::format("request body over the limit of {} bytes", options.limits.max_request_bytes);
      }
      send_error(res, type, message);
    });
    http.set_exception_handler([this](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
      send_error(res, ServiceErrorType::kInternal, "internal error");
    });
    http.set_logger([this](const httplib::Request& req, const httplib::Response& res) {
      metrics.record_request(endpoint_label(req.path), res.status);
      if (res.status >= 400) metrics.record_error(error_type_name(error_type_for_status(res.status)));
    });
  }

  void describe_map() {
    const ObfuscationScheme& scheme = localizer.query_scheme();
    form = query_form(scheme);
    scheme_name = scheme.to_string();
    const RetrievalConfig retrieval = RetrievalConfig::from_json(localizer.metadata().retrieval);
    if (retrieval.method == RetrievalMethod::kVlad) vocabulary = MapDatabase::open(map_path).get_blob("vlad_vocabulary");
    const bool client_descriptor = vocabulary && retrieval.source == RetrievalSource::kOriginal;
    map_json = {
        {"scheme", scheme.to_json()},
        {"scheme_name", scheme_name},
        {"query_form", query_form_name(form)},
        {"accepted_formats", accepted_formats(form)},
        {"references", localizer.num_references()},
        {"retrieval", retrieval.to_json()},
        {"client_computes_descriptor", client_descriptor},
        {"defaults", localize_options_to_json(options.localize)},
        {"limits",
         {{"max_request_bytes", options.limits.max_request_bytes},
          {"max_pixels", options.limits.max_pixels},
          {"max_top_k", options.limits.max_top_k}}},
        {"conventions",
         {{"pose", "world-to-camera (COLMAP / hloc): x_cam = R(qvec) x_world + tvec, qvec = [w, x, y, z]"},
          {"camera", "COLMAP model name, width, height and parameters of the query image as sent"},
          {"pixels", "COLMAP: the centre of the top-left pixel is (0.5, 0.5); no EXIF rotation"},
          {"global_descriptor", "float32 little-endian, computed on the original photo with GET /v1/map/vocabulary"},
          {"seed", "the obfuscation seed is the client's; the server never obfuscates"}}},
        {"map_created_at", localizer.metadata().created_at},
        {"obscura_version", OBSCURA_VERSION},
    };
  }
};

LocalizationServer::LocalizationServer(const fs::path& map_path, const LocalizerSetup& setup,
                                       const ServerOptions& options) {
  options.check();
  impl_ = std::make_unique<Impl>(map_path, setup, options);
  impl_->describe_map();
  impl_->install_routes();
}

LocalizationServer::~LocalizationServer() { stop(); }

int LocalizationServer::bind() {
  Impl& impl = *impl_;
  int port = impl.options.port;
  if (port == 0) {
    port = impl.http.bind_to_any_port(impl.options.bind_address);
    if (port < 0) fail("cannot listen on {} (any port)", impl.options.bind_address);
  } else if (!impl.http.bind_to_port(impl.options.bind_address, port)) {
    fail("cannot listen on {}:{} (in use, or not an address of this machine)", impl.options.bind_address, port);
  }
  impl.bound = true;
  return port;
}

void LocalizationServer::serve() {
  Impl& impl = *impl_;
  if (!impl.bound) bind();
  if (impl.stopping) return;
  // stop() may come before httplib counts as running, when its own stop() does nothing;
  // this watcher repeats it until the accept loop has ended.
  std::atomic<bool> done{false};
  std::thread watcher([&] {
    while (!done) {
      if (impl.stopping && impl.http.is_running()) impl.http.stop();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  impl.http.listen_after_bind();
  done = true;
  watcher.join();
}

void LocalizationServer::stop() {
  impl_->stopping = true;
  if (impl_->http.is_running()) impl_->http.stop();
}

const Localizer& LocalizationServer::localizer() const { return impl_->localizer; }

std::string LocalizationServer::metrics_text() const { return impl_->metrics.prometheus_text(); }

}  // namespace obscura
