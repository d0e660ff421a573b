#pragma once

#include <string>

#include "obscura/features/binary_rendering.h"
#include "obscura/util/params.h"

namespace obscura {

// Options every extractor understands. An extractor's own defaults (XFeat keeps fewer
// keypoints than SIFT) come in through `defaults`.
struct ExtractionOptions {
  int max_keypoints = 8192;  // strongest kept; 0 keeps all
  int max_size = 1600;       // longer image side is scaled down to this first; 0: never
  bool even_distribution = false;  // spread the kept keypoints over the image
  int distribution_cells = 16;     // grid cells along the longer side for spreading
  // Applied to the full-size grey image first. The default renders two-valued images
  // (borders, edge maps) as distance transforms and leaves photos alone.
  BinaryRenderingOptions rendering{.mode = BinaryRendering::kAuto};

  // Reads max_keypoints, max_size, even, cells, render, render_range from `params`, the rest from `defaults`.
  static ExtractionOptions from_params(const Params& params, const ExtractionOptions& defaults);
  void check() const;
  // Canonical "max_keypoints=...,max_size=...,..." form, part of extractor signatures.
  std::string to_string() const;
};

}  // namespace obscura
