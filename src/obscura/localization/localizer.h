#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "obscura/localization/localization_result.h"
#include "obscura/localization/localize_options.h"
#include "obscura/localization/query_input.h"
#include "obscura/map/map_database.h"
#include "obscura/obfuscation/scheme.h"

namespace obscura {

struct LocalizerSetup {
  std::filesystem::path models_dir;
  // Obfuscate queries with another scheme than the map's (the paper's asymmetric
  // setups, e.g. original queries against an obfuscated map). Empty: the map's scheme.
  std::optional<ObfuscationScheme> query_obfuscation;
};

// A loaded map ready to localize queries. localize() is const and safe to call from
// several threads at once.
class Localizer {
 public:
  Localizer(const std::filesystem::path& map_path, const LocalizerSetup& setup);
  ~Localizer();
  Localizer(const Localizer&) = delete;
  Localizer& operator=(const Localizer&) = delete;

  LocalizationResult localize(const QueryInput& query, const LocalizeOptions& options) const;

  const MapMetadata& metadata() const;
  const ObfuscationScheme& map_scheme() const;
  const ObfuscationScheme& query_scheme() const;
  size_t num_references() const;
  // What the map's features were stored with (ImportedFeatures::signature() for imported
  // ones); a query's imported features must carry the same.
  const std::string& feature_signature() const;
  std::vector<std::string> reference_image_names() const;
  // The pose of reference `name`; nothing when the map has no such reference.
  std::optional<Rigid3d> reference_pose(const std::string& name) const;
  // The global descriptor of a query photo as the map's retrieval expects it (what a
  // client computes locally; for the original scheme, of the photo as sent, JPEG-encoded);
  // nothing for maps that retrieve without descriptors.
  std::optional<Eigen::VectorXf> global_descriptor(const cv::Mat& original) const;
  // Obfuscates `image` with the query scheme (what a client sends).
  cv::Mat obfuscate_query(const cv::Mat& image, const std::string& name, uint64_t seed) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace obscura
