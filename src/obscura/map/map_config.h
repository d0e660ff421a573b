#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "obscura/util/params.h"

namespace obscura {

// The local features a map caches and a query must use: an extractor name (see
// extractor_names()) and its options, or features imported from an hloc file
// (extractor "hloc", params file=FEATURES.h5; features/imported_features.h).
struct FeatureConfig {
  std::string extractor = "sift";
  Params params;

  // "hloc:FILE" (imported) or an extractor name, with its key=value settings.
  static FeatureConfig parse(const std::string& features, const Params& params);
  // The hloc file of imported features; nothing for an extractor.
  std::optional<std::filesystem::path> imported_file() const;
  nlohmann::json to_json() const;
  static FeatureConfig from_json(const nlohmann::json& json);
};

// The signature the map's features are stored with (FeatureExtractor::signature(), or
// ImportedFeatures::signature()): equal signatures, interchangeable features.
std::string feature_signature(const FeatureConfig& config, const std::filesystem::path& models_dir);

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

// The retrieval extractor's settings a map of `scheme_method` gets unless told otherwise.
// Private schemes: the photo is described at 640 px, 7.3x less CPU on the client than at
// full size, with the nearest reference ranked as high or higher on every shared scene
// (docs/performance.md). "original": the extractor's defaults, because the query's
// RootSIFT then comes free from the SIFT it is matched with.
Params retrieval_extractor_defaults(const std::string& scheme_method);

// How references are retrieved for a query. Extra VLAD options go in `params`.
struct RetrievalConfig {
  RetrievalMethod method = RetrievalMethod::kVlad;
  RetrievalSource source = RetrievalSource::kOriginal;
  std::string extractor = "rootsift";  // local features VLAD aggregates
  // Settings of that extractor (max_size, max_keypoints, ...). The client computes the
  // query's descriptor on its phone with exactly these, so they are part of the map. Empty:
  // the extractor's own defaults, as maps built before the setting existed read.
  Params extractor_params;
  Params params;

  nlohmann::json to_json() const;
  static RetrievalConfig from_json(const nlohmann::json& json);
};

// Whether retrieval settings stored in a map (possibly by an older Obscura, without the
// fields added since, which read as the extractor's defaults) are `config`. The extractor
// settings are compared as the extractor reads them, so that defaults spelled out
// (`--retrieval-feature-set max_size=1600` for RootSIFT) equal an old map's none.
bool same_retrieval_settings(const nlohmann::json& stored, const RetrievalConfig& config);

}  // namespace obscura
