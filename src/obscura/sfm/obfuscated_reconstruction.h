#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "obscura/map/map_config.h"
#include "obscura/obfuscation/scheme.h"
#include "obscura/sfm/colmap_runner.h"
#include "obscura/sfm/image_pairs.h"

namespace obscura {

struct ObfuscatedSfmOptions {
  std::filesystem::path images_dir;  // original photos
  ObfuscationScheme obfuscation;
  ColmapOptions colmap;
  // What COLMAP reconstructs from: "colmap" (its SIFT on the obfuscated images),
  // "obscura" (Obscura's features, the ones a map of these images holds and a query
  // is matched with, and Obscura's matcher), or "auto": obscura when every obfuscated
  // image is two-valued (segment borders, edges), where COLMAP's SIFT on the raw lines
  // finds too few repeatable features to start a reconstruction; colmap otherwise.
  std::string feature_source = "auto";
  FeatureConfig features;  // for obscura: the extractor and its settings, as `map build --features`
  ImagePairOptions pairs;  // for obscura: which pairs are matched
  std::filesystem::path workspace;   // obfuscated images, COLMAP database and log
  std::filesystem::path models_dir;
  uint64_t seed = 0;
  int jobs = 1;
  void check() const;
};

// Called after each obfuscated image with (done, total), and with each step.
struct ObfuscatedSfmProgress {
  std::function<void(size_t done, size_t total)> obfuscated;
  ColmapStepCallback step;
};

struct ObfuscatedSfmSummary : ColmapRunSummary {
  std::string feature_source;  // "colmap" or "obscura", as resolved
  std::string features;        // with obscura: the extractor's signature
  int pairs = 0;               // with obscura: image pairs matched
};

// The "end-to-end" mapping of the paper: obfuscates every image of `images_dir` (as a
// client would before uploading) into `workspace`/images as lossless PNG, reconstructs
// them with COLMAP, and writes the model to `out_dir` with the original image names, so
// it can be aligned to ground truth and used as a map's poses. COLMAP's presence and
// option names are checked before the obfuscation starts.
ObfuscatedSfmSummary reconstruct_obfuscated(const ObfuscatedSfmOptions& options, const std::filesystem::path& out_dir,
                                            const ObfuscatedSfmProgress& progress = {});

}  // namespace obscura
