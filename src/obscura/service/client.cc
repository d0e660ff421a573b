#include "obscura/service/client.h"

#include <chrono>
#include <future>

#include <httplib.h>

#include "obscura/features/extractor.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/retrieval/vlad.h"
#include "obscura/util/error.h"
#include "obscura/util/stopwatch.h"

namespace obscura {
namespace fs = std::filesystem;

MapInfo MapInfo::from_json(const nlohmann::json& json) {
  try {
    MapInfo info;
    info.scheme = resolve_scheme(ObfuscationScheme::from_json(json.at("scheme")));
    info.query_form = json.at("query_form").get<std::string>();
    info.references = json.at("references").get<int64_t>();
    info.retrieval = RetrievalConfig::from_json(json.at("retrieval"));
    info.client_computes_descriptor = json.at("client_computes_descriptor").get<bool>();
    if (json.contains("limits")) {
      info.max_request_bytes = json["limits"].value("max_request_bytes", size_t{0});
      info.read_timeout_s = json["limits"].value("read_timeout_s", 0);
    }
    return info;
  } catch (const nlohmann::json::exception& e) {
    fail("/v1/map: unexpected answer ({})", e.what());
  }
}

struct QueryEncoder::Impl {
  fs::path models_dir;
  std::unique_ptr<Obfuscator> obfuscator;
  std::optional<VladVocabulary> vocabulary;
  std::unique_ptr<FeatureExtractor> retrieval_extractor;
  // The original scheme: the descriptor is of the photo as sent, as the localizer's own.
  bool describe_sent_photo = false;
};

QueryEncoder::QueryEncoder(const MapInfo& map, const std::optional<std::string>& vocabulary,
                           const fs::path& models_dir, bool allow_original)
    : impl_(std::make_unique<Impl>()) {
  if (map.scheme.method == "original" && !allow_original) {
    fail("the server's map takes original photos (scheme \"original\"): refusing to send the unobfuscated photo "
         "(pass --allow-original to send it anyway)");
  }
  impl_->models_dir = models_dir;
  impl_->obfuscator = make_obfuscator(map.scheme, models_dir);
  if (map.client_computes_descriptor) {
    if (!vocabulary) fail("the map retrieves with descriptors of original photos, but no vocabulary was given");
    impl_->vocabulary = deserialize_vlad_vocabulary(*vocabulary, "the server's vocabulary");
    // As the localizer builds it: the map's retrieval extractor with the map's settings.
    impl_->retrieval_extractor = make_extractor(map.retrieval.extractor, map.retrieval.extractor_params, models_dir);
    impl_->describe_sent_photo = map.scheme.method == "original";
  }
}

QueryEncoder::~QueryEncoder() = default;

EncodedQuery QueryEncoder::encode(const cv::Mat& original, const std::string& name, uint64_t seed) const {
  const Stopwatch total;
  EncodedQuery query;
  const auto describe = [&](const cv::Mat& photo) {
    const Stopwatch watch;
    query.global_descriptor = vlad_encode(*impl_->vocabulary, impl_->retrieval_extractor->extract(photo));
    query.timings.descriptor_ms = watch.total_ms();
  };
  // The descriptor of the original photo needs nothing from the obfuscation: on a phone's
  // second core it costs no waiting.
  std::future<void> descriptor;
  if (impl_->vocabulary && !impl_->describe_sent_photo) {
    descriptor = std::async(std::launch::async, describe, std::cref(original));
  }
  const Stopwatch obfuscation;
  const ObfuscatedImage obfuscated = impl_->obfuscator->apply(original, {impl_->models_dir, seed, name});
  query.format = auto_image_format(obfuscated);
  query.image = encode_image(obfuscated.image, query.format);
  query.timings.obfuscate_ms = obfuscation.total_ms();
  if (descriptor.valid()) descriptor.get();
  if (impl_->vocabulary && impl_->describe_sent_photo) describe(decode_image(query.image, {}, name));
  query.timings.total_ms = total.total_ms();
  return query;
}

std::string describe_error(const ServiceReply& reply) {
  if (reply.body.is_object() && reply.body.contains("error") && reply.body["error"].is_object()) {
    const nlohmann::json& error = reply.body["error"];
    return fmt::format("{} ({}): {}", reply.status, error.value("type", ""), error.value("message", ""));
  }
  return std::to_string(reply.status);
}

void ClientOptions::check() const {
  if (connect_timeout_s < 1) fail("--connect-timeout must be at least 1 s");
  if (timeout_s < 1) fail("--timeout must be at least 1 s");
  if (max_response_bytes == 0) fail("--max-response-bytes must be positive");
}

struct ServiceClient::Impl {
  std::string url;
  size_t max_response_bytes = 0;
  httplib::Headers headers;
  std::unique_ptr<httplib::Client> http;

  // Sends `request`, keeping at most max_response_bytes of the answer; throws when no
  // (complete) answer comes.
  ServiceReply send(httplib::Request request, const std::string& what, size_t bytes_sent) const {
    std::string body;
    bool over_limit = false;
    request.content_receiver = [&](const char* data, size_t size, uint64_t, uint64_t) {
      if (body.size() + size > max_response_bytes) {
        over_limit = true;
        return false;
      }
      body.append(data, size);
      return true;
    };
    for (const auto& [name, value] : headers) request.headers.emplace(name, value);
    const auto start = std::chrono::steady_clock::now();
    const httplib::Result result = http->send(request);
    if (over_limit) fail("{}{}: the answer is over {} bytes (--max-response-bytes)", url, what, max_response_bytes);
    if (!result) {
      std::string reason = httplib::to_string(result.error());
      if (result.error() == httplib::Error::SSLServerVerification) {
        reason += ": the server's certificate is not trusted for this host (give its CA with --ca-file)";
      }
      fail("{}{}: no answer ({})", url, what, reason);
    }
    ServiceReply reply;
    reply.status = result->status;
    reply.bytes_sent = bytes_sent;
    reply.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    reply.raw_body = std::move(body);
    reply.body = nlohmann::json::parse(reply.raw_body, nullptr, /*allow_exceptions=*/false);
    if (reply.body.is_discarded()) reply.body = reply.raw_body;
    return reply;
  }

  ServiceReply get(const std::string& path) const {
    httplib::Request request;
    request.method = "GET";
    request.path = path;
    return send(std::move(request), path, 0);
  }
};

ServiceClient::ServiceClient(const std::string& url, const ClientOptions& options) : impl_(std::make_unique<Impl>()) {
  options.check();
  const bool https = url.rfind("https://", 0) == 0;
  if (!https && url.rfind("http://", 0) != 0) fail("--server {}: expected http://HOST:PORT or https://HOST:PORT", url);
  impl_->url = url;
  impl_->max_response_bytes = options.max_response_bytes;
  impl_->http = std::make_unique<httplib::Client>(url);
  if (!impl_->http->is_valid()) fail("--server {}: expected http://HOST:PORT or https://HOST:PORT", url);
  if (https) {
    // Verified against --ca-file, else the system's CAs.
    impl_->http->enable_server_certificate_verification(true);
    if (!options.ca_file.empty()) {
      if (!fs::is_regular_file(options.ca_file)) fail("--ca-file {}: no such file", options.ca_file.string());
      impl_->http->set_ca_cert_path(options.ca_file.string());
    }
  } else if (!options.ca_file.empty()) {
    fail("--ca-file is for https:// servers, not {}", url);
  }
  impl_->http->set_connection_timeout(options.connect_timeout_s);
  impl_->http->set_read_timeout(options.timeout_s);
  impl_->http->set_write_timeout(options.timeout_s);
  if (!options.api_key.empty()) impl_->headers.emplace("Authorization", "Bearer " + options.api_key);
}

ServiceClient::~ServiceClient() = default;

ServiceReply ServiceClient::get(const std::string& path) { return impl_->get(path); }

MapInfo ServiceClient::map_info() {
  const ServiceReply reply = get("/v1/map");
  if (reply.status != 200) fail("{}/v1/map: server answered {}", impl_->url, describe_error(reply));
  return MapInfo::from_json(reply.body);
}

std::string ServiceClient::vocabulary() {
  ServiceReply reply = get("/v1/map/vocabulary");
  if (reply.status != 200) fail("{}/v1/map/vocabulary: server answered {}", impl_->url, describe_error(reply));
  return std::move(reply.raw_body);
}

ServiceReply ServiceClient::localize(const EncodedQuery& query, const std::string& name, const Camera& camera,
                                     const QueryOptions& options) {
  std::vector<MultipartPart> parts;
  parts.push_back({"image", query.image, std::string("query") + std::string(image_format_extension(query.format)),
                   query.format == ImageFormat::jpg       ? "image/jpeg"
                   : query.format == ImageFormat::pbm_zst ? "application/zstd"
                                                          : "image/png"});
  parts.push_back({"query", query_json(name, camera, options).dump(), "", "application/json"});
  if (query.global_descriptor) {
    parts.push_back(
        {"global_descriptor", encode_global_descriptor(*query.global_descriptor), "", "application/octet-stream"});
  }
  size_t bytes = 0;
  for (const MultipartPart& part : parts) bytes += part.content.size();
  httplib::Request request;
  request.method = "POST";
  request.path = "/v1/localize";
  const std::string boundary = multipart_boundary(parts);
  request.body = multipart_body(parts, boundary);
  request.headers.emplace("Content-Type", "multipart/form-data; boundary=" + boundary);
  return impl_->send(std::move(request), "/v1/localize", bytes);
}

QueryEncoder query_encoder_for(ServiceClient& client, const fs::path& models_dir, bool allow_original) {
  const MapInfo map = client.map_info();
  std::optional<std::string> vocabulary;
  if (map.client_computes_descriptor) vocabulary = client.vocabulary();
  return QueryEncoder(map, vocabulary, models_dir, allow_original);
}

}  // namespace obscura
