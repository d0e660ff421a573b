#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "obscura/util/params.h"

namespace obscura {

// The local features a map caches and a query must use: an extractor name (see
// extractor_names()) and its options.
struct FeatureConfig {
  std::string extractor = "sift";
  Params params;

  nlohmann::json to_json() const;
  static FeatureConfig from_json(const nlohmann::json& json);
};

// How references are retrieved for a query. `method` "vlad" trains a VLAD vocabulary on
// the map's local features of `source` images: "original" images, as the paper does
// (the client computes the query's descriptor on its original photo; a pooled global
// descriptor is not considered to leak image detail), or "obfuscated" images. "none"
// matches every reference (small maps). Extra VLAD options go in `params`.
struct RetrievalConfig {
  std::string method = "vlad";
  std::string source = "original";
  std::string extractor = "rootsift";  // local features VLAD aggregates
  Params params;

  nlohmann::json to_json() const;
  static RetrievalConfig from_json(const nlohmann::json& json);
  void check() const;
};

// The seed used to obfuscate one image: a map's seed mixed with the image name, so every
// image gets its own random colours and the result does not depend on processing order.
uint64_t image_seed(uint64_t seed, const std::string& name);

}  // namespace obscura
