#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "obscura/geometry/camera.h"
#include "obscura/io/image_codec.h"
#include "obscura/map/map_config.h"
#include "obscura/obfuscation/scheme.h"
#include "obscura/service/request_parsing.h"

namespace obscura {

// What GET /v1/map tells a client: the scheme to obfuscate with and whether (and how)
// to compute a global descriptor on the original photo.
struct MapInfo {
  ObfuscationScheme scheme;   // resolved, what the server accepts
  std::string query_form;     // "two-valued" | "piecewise-constant" | "unconstrained"
  int64_t references = 0;
  RetrievalConfig retrieval;  // method "none" when every reference is matched
  // The client computes the query's descriptor from its original photo (retrieval on
  // originals, as in the paper) with the vocabulary from GET /v1/map/vocabulary.
  bool client_computes_descriptor = false;
  // The server's limits (0 when it does not say).
  size_t max_request_bytes = 0;
  int read_timeout_s = 0;

  // Throws naming the field when `json` is not a /v1/map answer.
  static MapInfo from_json(const nlohmann::json& json);
};

// What a client sends for one photo: the obfuscated image, encoded as the localizer
// encodes its own queries (lossless for two-valued and segment images, JPEG otherwise),
// and the descriptor of the original.
struct EncodedQuery {
  std::string image;
  ImageFormat format = ImageFormat::png;
  std::optional<Eigen::VectorXf> global_descriptor;
  // The client's own time (ms): obfuscating and encoding the image, computing the
  // descriptor, and both together (they run side by side where the descriptor is of the
  // original photo, so `total` is near the longer of the two).
  struct Timings {
    double obfuscate_ms = 0;
    double descriptor_ms = 0;
    double total_ms = 0;
  } timings;
};

// The client side of the service: everything that touches the original photo happens
// here. Built once per map; encode() is const and safe to call from several threads.
class QueryEncoder {
 public:
  // `vocabulary` is the serialized VLAD vocabulary (needed when the client computes
  // descriptors). Throws when the map's scheme is "original" (the photo itself would be
  // sent) unless `allow_original`: a server must not be able to ask for the photo.
  QueryEncoder(const MapInfo& map, const std::optional<std::string>& vocabulary,
               const std::filesystem::path& models_dir, bool allow_original = false);
  ~QueryEncoder();
  QueryEncoder(const QueryEncoder&) = delete;
  QueryEncoder& operator=(const QueryEncoder&) = delete;

  // `name` and `seed` as for `obscura localize` (random-colour schemes mix them).
  EncodedQuery encode(const cv::Mat& original, const std::string& name, uint64_t seed) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct ClientOptions {
  std::string api_key;  // sent as "Authorization: Bearer KEY" when not empty
  int connect_timeout_s = 10;
  int timeout_s = 120;  // read / write
  // https: the CA certificates (PEM) the server's certificate must chain to; empty: the
  // system's. The certificate is always verified, its name against the URL's host.
  std::filesystem::path ca_file;
  // Longest answer read from a server; a longer one is an error, not a memory hog.
  size_t max_response_bytes = 256u << 20;
  void check() const;
};

// One HTTP answer. `body` is the parsed JSON (null when the body is not JSON).
struct ServiceReply {
  int status = 0;
  nlohmann::json body;
  std::string raw_body;
  size_t bytes_sent = 0;  // request body payload: image + descriptor + query JSON
  double seconds = 0;
};

// "401 (unauthorized): missing API key ..." for an error reply.
std::string describe_error(const ServiceReply& reply);

// A connection to one server. Not for concurrent use: give each thread its own.
class ServiceClient {
 public:
  // `url` like "http://127.0.0.1:8080" or "https://host:8443". Throws when it is neither.
  ServiceClient(const std::string& url, const ClientOptions& options);
  ~ServiceClient();
  ServiceClient(const ServiceClient&) = delete;
  ServiceClient& operator=(const ServiceClient&) = delete;

  // GET /v1/map; throws naming the server and status when it fails.
  MapInfo map_info();
  // GET /v1/map/vocabulary (the serialized VLAD vocabulary).
  std::string vocabulary();
  // POST /v1/localize. Throws only when no answer came (connection, timeout); HTTP
  // errors come back as a reply with their status.
  ServiceReply localize(const EncodedQuery& query, const std::string& name, const Camera& camera,
                        const QueryOptions& options);
  // GET `path`, for /healthz and /metrics.
  ServiceReply get(const std::string& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The encoder for the map `client` serves: its scheme, and its vocabulary when the client
// computes the global descriptor (what `obscura client` sends).
QueryEncoder query_encoder_for(ServiceClient& client, const std::filesystem::path& models_dir,
                               bool allow_original = false);

}  // namespace obscura
