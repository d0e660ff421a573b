#include "obscura/service/server.h"

#include <atomic>
#include <chrono>
#include <thread>

#include <httplib.h>

#include "obscura/localization/localization_json.h"
#include "obscura/map/map_config.h"
#include "obscura/map/map_database.h"
#include "obscura/service/api_key.h"
#include "obscura/service/http_server.h"
#include "obscura/service/metrics.h"
#include "obscura/service/privacy_guard.h"
#include "obscura/service/request_parsing.h"
#include "obscura/service/service_error.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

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

bool carries_body(const std::string& method) {
  return method == "POST" || method == "PUT" || method == "PATCH" || method == "DELETE" || method == "PRI";
}

std::optional<std::string> single_header(const httplib::Request& req, const char* name) {
  const size_t count = req.get_header_value_count(name);
  if (count == 0) return std::nullopt;
  if (count > 1) throw ServiceError(ServiceErrorType::kBadRequest, fmt::format("header {} given {} times", name, count));
  return req.get_header_value(name);
}

ConnectionBudget connection_budget(const RequestLimits& limits) {
  ConnectionBudget budget;
  budget.read_deadline = std::chrono::seconds(limits.read_timeout_s);
  budget.write_deadline = std::chrono::seconds(limits.write_timeout_s);
  // The parts are counted against max_request_bytes as they arrive; this bounds what
  // the chunked and multipart framing around them may add.
  budget.max_body_bytes = 2 * limits.max_request_bytes + (64 << 10);
  return budget;
}

std::shared_ptr<SSL_CTX> tls_context(const ServerOptions& options) {
  if (options.tls_certificate.empty()) return nullptr;
  return make_tls_server_context(options.tls_certificate, options.tls_private_key);
}

}  // namespace

void ServerOptions::check() const {
  if (bind_address.empty()) fail("--bind must not be empty");
  if (port < 0 || port > 65535) fail("--port {}: expected 0..65535 (0: any free port)", port);
  if (threads < 1 || threads > 1024) fail("--threads {}: expected 1..1024", threads);
  if (queue_capacity < 0) fail("--queue {}: expected 0 or more", queue_capacity);
  if (tls_certificate.empty() != tls_private_key.empty()) fail("--tls-cert and --tls-key go together");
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
  GuardedHttpServer http;
  std::atomic<bool> stopping{false};
  bool bound = false;

  Impl(const fs::path& map, const LocalizerSetup& setup, const ServerOptions& server_options)
      : options(server_options),
        map_path(map),
        localizer(map, setup),
        http(options.threads, static_cast<size_t>(options.queue_capacity), connection_budget(options.limits),
             tls_context(options)) {}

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

  // Requests with a body are checked from their head, before any of the body is read:
  // only POST /v1/localize takes one, unencoded, with a valid length.
  httplib::Server::HandlerResponse check_head(const httplib::Request& req, httplib::Response& res) {
    if (!carries_body(req.method)) return httplib::Server::HandlerResponse::Unhandled;
    try {
      if (req.method != "POST" || req.path != "/v1/localize") {
        throw ServiceError(ServiceErrorType::kNotFound, fmt::format("no endpoint {} {}", req.method, req.path));
      }
      BodyFraming framing;
      framing.content_length = single_header(req, "Content-Length");
      framing.transfer_encoding = single_header(req, "Transfer-Encoding");
      framing.content_encoding = single_header(req, "Content-Encoding");
      check_body_framing(framing, options.limits);
    } catch (const ServiceError& e) {
      send_error(res, e.type(), e.what());
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  }

  // Why the connection stopped delivering the request, as the error to answer.
  ServiceError incomplete_request(const std::string& what) const {
    const ConnectionStream* connection = GuardedHttpServer::current_connection();
    if (connection && connection->refusal() == ReadRefusal::kDeadline) {
      return ServiceError(ServiceErrorType::kRequestTimeout,
                          fmt::format("the request did not arrive within --read-timeout {} s", options.limits.read_timeout_s));
    }
    return ServiceError(ServiceErrorType::kBadRequest, what);
  }

  // The multipart body, its parts counted against max_request_bytes as they arrive
  // (chunked bodies included).
  RequestParts read_parts(const httplib::ContentReader& reader) const {
    RequestParts parts;
    RequestPart* current = nullptr;
    size_t received = 0;
    bool over_limit = false;
    std::string duplicate;
    const bool complete = reader(
        [&](const httplib::MultipartFormData& file) {
          const auto [part, inserted] = parts.emplace(file.name, RequestPart{"", file.content_type, file.filename});
          if (!inserted) duplicate = file.name;
          current = &part->second;
          return inserted;
        },
        [&](const char* data, size_t size) {
          received += size;
          if (received > options.limits.max_request_bytes) over_limit = true;
          if (over_limit || !current) return false;
          current->content.append(data, size);
          return true;
        });
    if (!duplicate.empty()) {
      throw ServiceError(ServiceErrorType::kBadRequest, fmt::format("form field \"{}\" given twice", duplicate));
    }
    if (over_limit) {
      throw ServiceError(ServiceErrorType::kPayloadTooLarge,
                         fmt::format("request body over the limit of {} bytes", options.limits.max_request_bytes));
    }
    if (!complete) throw incomplete_request("truncated or malformed multipart body");
    return parts;
  }

  void localize(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& reader) {
    const auto start = std::chrono::steady_clock::now();
    if (!req.is_multipart_form_data()) {
      throw ServiceError(ServiceErrorType::kUnsupportedMediaType,
                         "expected Content-Type multipart/form-data with fields image, query (, global_descriptor)");
    }
    const RequestParts parts = read_parts(reader);
    const LocalizeRequest request = parse_localize_request(parts, options.localize, options.limits);
    check_query_encoding_in_scheme(request.image, form, scheme_name);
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
    json["solver_requested"] = pose_solver_name(request.options.solver);
    json["timings_ms"]["decode"] = decode_ms;
    json["timings_ms"]["privacy_guard"] = guard_ms;
    json["timings_ms"]["request"] = elapsed_ms(start);
    metrics.record_localization(result.localized, elapsed_ms(start) / 1000.0);
    res.set_content(json.dump(), "application/json");
  }

  void install_routes() {
    http.set_overload_answer(
        error_json(ServiceErrorType::kOverloaded, fmt::format("all {} workers are busy and {} requests wait; retry later",
                                                              options.threads, options.queue_capacity))
            .dump());
    http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      return check_head(req, res);
    });

    auto route = [this](bool needs_key, auto handler) {
      return [this, needs_key, handler](const httplib::Request& req, httplib::Response& res) {
        guarded(req, res, needs_key, handler);
      };
    };
    http.Post("/v1/localize",
              [this](const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& reader) {
                guarded(req, res, true, [&](const httplib::Request& r, httplib::Response& s) { localize(r, s, reader); });
              });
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
      const ConnectionStream* connection = GuardedHttpServer::current_connection();
      const ReadRefusal refusal = connection ? connection->refusal() : ReadRefusal::kNone;
      ServiceErrorType type = error_type_for_status(res.status);
      std::string message = fmt::format("HTTP {}", res.status);
      if (res.status == 400) message = "malformed request line or headers";
      if (refusal == ReadRefusal::kDeadline) {
        type = ServiceErrorType::kRequestTimeout;
        message = fmt::format("the request did not arrive within --read-timeout {} s", options.limits.read_timeout_s);
      } else if (refusal == ReadRefusal::kHeaderLineTooLong || refusal == ReadRefusal::kHeadTooLarge) {
        type = ServiceErrorType::kHeadersTooLarge;
        message = "a header line is over 8192 bytes or the request head over 64 KiB";
      }
      if (res.status == 404 || res.status == 405) message = fmt::format("no endpoint {} {}", req.method, req.path);
      if (res.status == 413) {
        message = fmt::format("request body over the limit of {} bytes", options.limits.max_request_bytes);
      }
      if (res.status == 414) message = "the request line (URL) is over 8192 bytes";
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
          {"max_top_k", options.limits.max_top_k},
          {"max_jpeg_scans", options.limits.max_jpeg_scans},
          {"read_timeout_s", options.limits.read_timeout_s}}},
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
  const int port = impl.http.bind(impl.options.bind_address, impl.options.port);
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
