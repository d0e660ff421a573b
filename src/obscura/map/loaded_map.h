#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "obscura/features/extractor.h"
#include "obscura/features/features.h"
#include "obscura/features/matcher.h"
#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/map/map_config.h"
#include "obscura/map/map_database.h"
#include "obscura/obfuscation/scheme.h"
#include "obscura/retrieval/retrieval_index.h"
#include "obscura/retrieval/vlad.h"

namespace obscura {

// One posed reference as a query needs it: its features decoded, its label map not yet.
struct LoadedReference {
  std::string name;
  Camera camera;
  Rigid3d cam_from_world;
  Features features;
  std::string labels;  // compressed label map (segment schemes), decoded when refining
};

// A complete map read into memory for localization: the references with their features,
// the extractor and matcher its features need, and its retrieval index. Read-only after
// construction, so const use from several threads at once is safe.
struct LoadedMap {
  // Throws naming the file when the map is unfinished, empty or damaged.
  LoadedMap(const std::filesystem::path& map_path, const std::filesystem::path& models_dir);

  MapMetadata metadata;
  ObfuscationScheme scheme;
  // Null when the map's features were imported (FeatureConfig::imported_file()): a
  // query then brings its own (QueryInput::features).
  std::unique_ptr<FeatureExtractor> extractor;
  std::string feature_signature;  // what the references' features were stored with
  MatcherOptions matcher;
  std::vector<LoadedReference> references;
  std::map<std::string, int> index_of;  // reference name -> position in `references`

  RetrievalConfig retrieval;
  // With VLAD retrieval: the local features it aggregates, its vocabulary and the index
  // of the references' descriptors.
  std::unique_ptr<FeatureExtractor> retrieval_extractor;
  std::optional<VladVocabulary> vocabulary;
  std::unique_ptr<RetrievalIndex> index;

  // The global descriptor of `image` (of the kind retrieval.source says); nothing for
  // maps that retrieve without descriptors.
  std::optional<Eigen::VectorXf> describe(const cv::Mat& image) const;
};

}  // namespace obscura
