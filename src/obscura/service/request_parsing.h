#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "obscura/geometry/camera.h"
#include "obscura/localization/localizer.h"
#include "obscura/service/limits.h"

namespace obscura {

// One field of a multipart/form-data body.
struct RequestPart {
  std::string content;
  std::string content_type;
  std::string filename;
};
using RequestParts = std::map<std::string, RequestPart>;  // by field name

// The per-request options a client may set; everything else is the server's setting.
struct QueryOptions {
  std::optional<std::string> solver;  // "e5p1" | "lt"
  std::optional<int> top_k;
  std::optional<uint64_t> ransac_seed;
  std::optional<int> min_inliers;

  nlohmann::json to_json() const;  // only the fields that are set
};

// POST /v1/localize, as multipart/form-data:
//   image              the obfuscated query, encoded (bilevel PNG, PBM+zstd, PNG, JPEG)
//   query              JSON {"camera": {"model", "width", "height", "params"} or "MODEL W H P...",
//                            "name": "...", "options": {"solver", "top_k", "ransac_seed", "min_inliers"}}
//   global_descriptor  optional: the client's descriptor of its original photo, float32
//                      little-endian (application/octet-stream)
struct LocalizeRequest {
  std::string name = "query";
  std::string_view image;  // the encoded image, in the parsed parts
  Camera camera;
  std::optional<Eigen::VectorXf> global_descriptor;
  LocalizeOptions options;
};

// Throws ServiceError(kBadRequest) naming the field and what was expected.
LocalizeRequest parse_localize_request(const RequestParts& parts, const LocalizeOptions& defaults,
                                       const RequestLimits& limits);

// The client's side of the format above.
struct MultipartPart {
  std::string name, content, filename, content_type;
};
// A boundary that occurs in no part.
std::string multipart_boundary(const std::vector<MultipartPart>& parts);
std::string multipart_body(const std::vector<MultipartPart>& parts, const std::string& boundary);
nlohmann::json query_json(const std::string& name, const Camera& camera, const QueryOptions& options);
std::string encode_global_descriptor(const Eigen::VectorXf& descriptor);
// Throws ServiceError(kBadRequest) when the size is not a multiple of 4 or a value is not finite.
Eigen::VectorXf decode_global_descriptor(const std::string& bytes);

}  // namespace obscura
