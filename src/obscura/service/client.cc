#include "obscura/service/client.h"

#include <chrono>

#include <httplib.h>

#include "obscura/features/extractor.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/retrieval/vlad.h"
#include "obscura/util/error.h"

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
};

QueryEncoder::QueryEncoder(const MapInfo& map, const std::optional<std::string>& vocabulary,
                           const fs::path& models_dir)
    : impl_(std::make_unique<Impl>()) {
  impl_->models_dir = models_dir;
  impl_->obfuscator = make_obfuscator(map.scheme, models_dir);
  if (map.client_computes_descriptor) {
    if (!vocabulary) fail("the map retrieves with descriptors of original photos, but no vocabulary was given");
    impl_->vocabulary = deserialize_vlad_vocabulary(*vocabulary, "the server's vocabulary");
    // As the localizer builds it: the map's retrieval extractor with its defaults.
    impl_->retrieval_extractor = make_extractor(map.retrieval.extractor, {}, models_dir);
  }
}

QueryEncoder::~QueryEncoder() = default;

EncodedQuery QueryEncoder::encode(const cv::Mat& original, const std::string& name, uint64_t seed) const {
  const ObfuscatedImage obfuscated = impl_->obfuscator->apply(original, {impl_->models_dir, seed, name});
  EncodedQuery query;
  query.format = auto_image_format(obfuscated);
  query.image = encode_image(obfuscated.image, query.format);
  if (impl_->vocabulary) {
    query.global_descriptor = vlad_encode(*impl_->vocabulary, impl_->retrieval_extractor->extract(original));
  }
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
}

struct ServiceClient::Impl {
  std::string url;
  httplib::Headers headers;
  std::unique_ptr<httplib::Client> http;

  ServiceReply reply(const httplib::Result& result, const std::string& what, size_t bytes_sent,
                     std::chrono::steady_clock::time_point start) const {
    if (!result) fail("{}{}: no answer ({})", url, what, httplib::to_string(result.error()));
    ServiceReply reply;
    reply.status = result->status;
    reply.bytes_sent = bytes_sent;
    reply.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    reply.body = nlohmann::json::parse(result->body, nullptr, /*allow_exceptions=*/false);
    if (reply.body.is_discarded()) reply.body = result->body;
    return reply;
  }
};

ServiceClient::ServiceClient(const std::string& url, const ClientOptions& options) : impl_(std::make_unique<Impl>()) {
  options.check();
  if (url.rfind("http://", 0) != 0) fail("--server {}: expected http://HOST:PORT", url);
  impl_->url = url;
  impl_->http = std::make_unique<httplib::Client>(url);
  if (!impl_->http->is_valid()) fail("--server {}: expected http://HOST:PORT", url);
  impl_->http->set_connection_timeout(options.connect_timeout_s);
  impl_->http->set_read_timeout(options.timeout_s);
  impl_->http->set_write_timeout(options.timeout_s);
  if (!options.api_key.empty()) impl_->headers.emplace("Authorization", "Bearer " + options.api_key);
}

ServiceClient::~ServiceClient() = default;

ServiceReply ServiceClient::get(const std::string& path) {
  const auto start = std::chrono::steady_clock::now();
  return impl_->reply(impl_->http->Get(path.c_str(), impl_->headers), path, 0, start);
}

MapInfo ServiceClient::map_info() {
  const ServiceReply reply = get("/v1/map");
  if (reply.status != 200) fail("{}/v1/map: server answered {}", impl_->url, describe_error(reply));
  return MapInfo::from_json(reply.body);
}

std::string ServiceClient::vocabulary() {
  const httplib::Result result = impl_->http->Get("/v1/map/vocabulary", impl_->headers);
  if (!result) fail("{}/v1/map/vocabulary: no answer ({})", impl_->url, httplib::to_string(result.error()));
  if (result->status != 200) fail("{}/v1/map/vocabulary: status {}", impl_->url, result->status);
  return result->body;
}

ServiceReply ServiceClient::localize(const EncodedQuery& query, const std::string& name, const Camera& camera,
                                     const QueryOptions& options) {
  httplib::MultipartFormDataItems items;
  items.push_back({"image", query.image, std::string("query") + std::string(image_format_extension(query.format)),
                   query.format == ImageFormat::jpg       ? "image/jpeg"
                   : query.format == ImageFormat::pbm_zst ? "application/zstd"
                                                          : "image/png"});
  items.push_back({"query", query_json(name, camera, options).dump(), "", "application/json"});
  if (query.global_descriptor) {
    items.push_back(
        {"global_descriptor", encode_global_descriptor(*query.global_descriptor), "", "application/octet-stream"});
  }
  size_t bytes = 0;
  for (const httplib::MultipartFormData& item : items) bytes += item.content.size();
  const auto start = std::chrono::steady_clock::now();
  return impl_->reply(impl_->http->Post("/v1/localize", impl_->headers, items), "/v1/localize", bytes, start);
}

}  // namespace obscura
