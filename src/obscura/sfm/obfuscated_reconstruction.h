#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>

#include "obscura/obfuscation/scheme.h"
#include "obscura/sfm/colmap_runner.h"

namespace obscura {

struct ObfuscatedSfmOptions {
  std::filesystem::path images_dir;  // original photos
  ObfuscationScheme obfuscation;
  ColmapOptions colmap;
  std::filesystem::path workspace;   // obfuscated images, COLMAP database and log
  std::filesystem::path models_dir;
  uint64_t seed = 0;
  int jobs = 1;
  void check() const;
};

// Called after each obfuscated image with (done, total), and with each COLMAP step.
struct ObfuscatedSfmProgress {
  std::function<void(size_t done, size_t total)> obfuscated;
  ColmapStepCallback step;
};

// The "end-to-end" mapping of the paper: obfuscates every image of `images_dir` (as a
// client would before uploading) into `workspace`/images as lossless PNG, reconstructs
// them with COLMAP, and writes the model to `out_dir` with the original image names, so
// it can be aligned to ground truth and used as a map's poses.
ColmapRunSummary reconstruct_obfuscated(const ObfuscatedSfmOptions& options, const std::filesystem::path& out_dir,
                                        const ObfuscatedSfmProgress& progress = {});

}  // namespace obscura
