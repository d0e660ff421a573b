#include "obscura/service/request_parsing.h"

#include <bit>
#include <cmath>
#include <climits>
#include <cstring>

#include "obscura/service/service_error.h"

namespace obscura {
namespace {

static_assert(std::endian::native == std::endian::little, "descriptors are sent as little-endian float32");

[[noreturn]] void bad_request(const std::string& message) {
  throw ServiceError(ServiceErrorType::kBadRequest, message);
}

// A JSON integer in [min, max], never narrowed silently.
int integer_in_range(const nlohmann::json& value, const std::string& field, int64_t min, int64_t max) {
  const auto expected = [&] { return fmt::format("{}: expected an integer in {}..{}", field, min, max); };
  if (!value.is_number_integer()) bad_request(fmt::format("{}, got {}", expected(), value.dump().substr(0, 64)));
  if (value.is_number_unsigned() ? value.get<uint64_t>() > static_cast<uint64_t>(max)
                                 : value.get<int64_t>() < min || value.get<int64_t>() > max) {
    bad_request(fmt::format("{}, got {}", expected(), value.dump()));
  }
  return static_cast<int>(value.get<int64_t>());
}

constexpr int64_t kMaxImageSide = 1 << 20;

Camera parse_camera(const nlohmann::json& json) {
  try {
    if (json.is_string()) return Camera::parse(json.get<std::string>());
    if (!json.is_object()) bad_request("query.camera: expected \"MODEL WIDTH HEIGHT PARAMS...\" or an object");
    for (const char* key : {"model", "width", "height", "params"}) {
      if (!json.contains(key)) bad_request(fmt::format("query.camera: missing \"{}\"", key));
    }
    if (!json["model"].is_string() || !json["params"].is_array()) {
      bad_request("query.camera: expected model (string), width and height (integers) and params (numbers)");
    }
    const int width = integer_in_range(json["width"], "query.camera.width", 1, kMaxImageSide);
    const int height = integer_in_range(json["height"], "query.camera.height", 1, kMaxImageSide);
    std::vector<double> params;
    for (const nlohmann::json& value : json["params"]) {
      if (!value.is_number()) bad_request("query.camera.params: expected numbers");
      params.push_back(value.get<double>());
    }
    Camera camera(camera_model_from_name(json["model"].get<std::string>()), width, height, std::move(params));
    camera.validate();
    return camera;
  } catch (const ServiceError&) {
    throw;
  } catch (const Error& e) {
    bad_request(fmt::format("query.camera: {}", e.what()));
  }
}

LocalizeOptions parse_options(const nlohmann::json& json, const LocalizeOptions& defaults,
                              const RequestLimits& limits) {
  LocalizeOptions options = defaults;
  if (!json.is_object()) bad_request("query.options: expected an object");
  for (const auto& [key, value] : json.items()) {
    if (key == "solver") {
      if (!value.is_string()) bad_request("query.options.solver: expected \"e5p1\", \"lt\" or \"e5p1+lt\"");
      try {
        options.solver = parse_pose_solver(value.get<std::string>(), "query.options.solver");
      } catch (const Error& e) {
        bad_request(e.what());
      }
    } else if (key == "top_k") {
      options.top_k = integer_in_range(value, "query.options.top_k", 0, INT32_MAX);
    } else if (key == "min_inliers") {
      options.min_inliers = integer_in_range(value, "query.options.min_inliers", 0, INT32_MAX);
    } else if (key == "ransac_seed") {
      if (!value.is_number_unsigned()) bad_request("query.options.ransac_seed: expected a non-negative integer");
      options.ransac.seed = value.get<uint64_t>();
    } else {
      bad_request(fmt::format("query.options: unknown option \"{}\" (expected solver, top_k, ransac_seed, "
                              "min_inliers)",
                              key));
    }
  }
  if (options.top_k > limits.max_top_k) {
    bad_request(fmt::format("query.options.top_k: {} is over this server's limit of {}", options.top_k,
                            limits.max_top_k));
  }
  try {
    options.check();
  } catch (const Error& e) {
    bad_request(fmt::format("query.options.{}", e.what()));
  }
  return options;
}

}  // namespace

nlohmann::json QueryOptions::to_json() const {
  nlohmann::json json = nlohmann::json::object();
  if (solver) json["solver"] = *solver;
  if (top_k) json["top_k"] = *top_k;
  if (ransac_seed) json["ransac_seed"] = *ransac_seed;
  if (min_inliers) json["min_inliers"] = *min_inliers;
  return json;
}

LocalizeRequest parse_localize_request(const RequestParts& parts, const LocalizeOptions& defaults,
                                       const RequestLimits& limits) {
  for (const auto& [field, part] : parts) {
    if (field != "image" && field != "query" && field != "global_descriptor") {
      bad_request(fmt::format("unknown form field \"{}\" (expected image, query, global_descriptor)", field));
    }
  }
  const auto image = parts.find("image");
  if (image == parts.end()) bad_request("missing form field \"image\" (the obfuscated query image)");
  const auto query = parts.find("query");
  if (query == parts.end()) bad_request("missing form field \"query\" (JSON with the camera)");

  nlohmann::json json;
  try {
    json = nlohmann::json::parse(query->second.content);
  } catch (const nlohmann::json::parse_error& e) {
    bad_request(fmt::format("query: malformed JSON at byte {}", e.byte));
  } catch (const nlohmann::json::exception& e) {
    // e.g. a number beyond double's range (1e400)
    bad_request(fmt::format("query: unusable JSON ({})", e.what()));
  }
  if (!json.is_object()) bad_request("query: expected a JSON object");
  for (const auto& [key, value] : json.items()) {
    if (key != "camera" && key != "name" && key != "options") {
      bad_request(fmt::format("query: unknown key \"{}\" (expected camera, name, options)", key));
    }
  }
  if (!json.contains("camera")) bad_request("query: missing \"camera\"");

  LocalizeRequest request;
  request.image = image->second.content;
  request.camera = parse_camera(json["camera"]);
  if (json.contains("name")) {
    if (!json["name"].is_string() || json["name"].get<std::string>().size() > 256) {
      bad_request("query.name: expected a string of at most 256 characters");
    }
    request.name = json["name"].get<std::string>();
  }
  request.options = parse_options(json.value("options", nlohmann::json::object()), defaults, limits);
  const auto descriptor = parts.find("global_descriptor");
  if (descriptor != parts.end()) request.global_descriptor = decode_global_descriptor(descriptor->second.content);
  return request;
}

nlohmann::json query_json(const std::string& name, const Camera& camera, const QueryOptions& options) {
  return {{"name", name},
          {"camera",
           {{"model", camera_model_name(camera.model)},
            {"width", camera.width},
            {"height", camera.height},
            {"params", camera.params}}},
          {"options", options.to_json()}};
}

std::string multipart_boundary(const std::vector<MultipartPart>& parts) {
  for (uint64_t attempt = 0;; ++attempt) {
    const std::string boundary = fmt::format("obscura-boundary-{:016x}", attempt * 0x9E3779B97F4A7C15ull);
    bool unused = true;
    for (const MultipartPart& part : parts) unused = unused && part.content.find(boundary) == std::string::npos;
    if (unused) return boundary;
  }
}

std::string multipart_body(const std::vector<MultipartPart>& parts, const std::string& boundary) {
  std::string body;
  for (const MultipartPart& part : parts) {
    body += "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + part.name + "\"";
    if (!part.filename.empty()) body += "; filename=\"" + part.filename + "\"";
    body += "\r\nContent-Type: " + part.content_type + "\r\n\r\n" + part.content + "\r\n";
  }
  return body + "--" + boundary + "--\r\n";
}

std::string encode_global_descriptor(const Eigen::VectorXf& descriptor) {
  std::string bytes(static_cast<size_t>(descriptor.size()) * sizeof(float), '\0');
  std::memcpy(bytes.data(), descriptor.data(), bytes.size());
  return bytes;
}

Eigen::VectorXf decode_global_descriptor(const std::string& bytes) {
  if (bytes.empty() || bytes.size() % sizeof(float) != 0) {
    bad_request(fmt::format("global_descriptor: {} bytes, expected a non-empty multiple of 4 (float32)", bytes.size()));
  }
  Eigen::VectorXf descriptor(static_cast<Eigen::Index>(bytes.size() / sizeof(float)));
  std::memcpy(descriptor.data(), bytes.data(), bytes.size());
  if (!descriptor.allFinite()) bad_request("global_descriptor: holds a value that is not finite");
  return descriptor;
}

}  // namespace obscura
