#pragma once

#include <filesystem>
#include <optional>
#include <set>
#include <string>

#include "obscura/features/features.h"

namespace obscura {

// Local features another tool computed (hloc's features.h5: SuperPoint, ALIKED, DISK,
// ...), looked up by image name: what `--features hloc:FILE` selects instead of an
// extractor. The features must have been computed on the images as the map's scheme
// obfuscates them (for `original`, the photos themselves).
class ImportedFeatures {
 public:
  // Lists the file's images; fails naming the file when it holds none, or when its
  // first image has no descriptors.
  explicit ImportedFeatures(const std::filesystem::path& file);

  const std::filesystem::path& file() const { return file_; }
  // "hloc:STEM:DIMxTYPE" (STEM the file name without .h5, which hloc names after the
  // extractor's configuration, e.g. feats-superpoint-n4096-r1024). Maps store it with
  // their features; queries and map must agree on it.
  const std::string& signature() const { return signature_; }
  bool has(const std::string& image_name) const { return names_.count(image_name) > 0; }

  // The features of `image_name` (Features::extractor = signature()). With an expected
  // image size, an `image_size` in the file that differs is an error (keypoints of a
  // resized image).
  Features of(const std::string& image_name, std::optional<cv::Size> expected_size = std::nullopt) const;

 private:
  std::filesystem::path file_;
  std::set<std::string> names_;
  std::string signature_;
};

}  // namespace obscura
