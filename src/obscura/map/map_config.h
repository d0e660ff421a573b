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

enum class RetrievalMethod {
  kVlad,  // a VLAD vocabulary trained on the map's local features
  kNone,  // every reference is matched (small maps)
};
// "vlad" | "none"; throws naming `field` otherwise.
RetrievalMethod parse_retrieval_method(const std::string& name, const std::string& field = "retrieval.method");
std::string retrieval_method_name(RetrievalMethod method);

// The images global descriptors are computed on: "original" images, as the paper does
// (the client computes the query's descriptor on its original photo; a pooled global
// descriptor is not considered to leak image detail), or "obfuscated" images.
enum class RetrievalSource { kOriginal, kObfuscated };
RetrievalSource parse_retrieval_source(const std::string& name, const std::string& field = "retrieval.source");
std::string retrieval_source_name(RetrievalSource source);

// How references are retrieved for a query. Extra VLAD options go in `params`.
struct RetrievalConfig {
  RetrievalMethod method = RetrievalMethod::kVlad;
  RetrievalSource source = RetrievalSource::kOriginal;
  std::string extractor = "rootsift";  // local features VLAD aggregates
  Params params;

  nlohmann::json to_json() const;
  static RetrievalConfig from_json(const nlohmann::json& json);
};

}  // namespace obscura
