#pragma once

#include <opencv2/core.hpp>

#include "obscura/util/params.h"

namespace obscura {

// Canny edges as in the paper: CLAHE on the grey image (against lighting changes),
// Gaussian 3x3, Canny with the L1 gradient and Sobel 3x3; thresholds high enough to drop
// small detail (texture, small text) while keeping facade structure.
struct CannyOptions {
  double low = 100;         // hysteresis thresholds on the L1 Sobel gradient
  double high = 200;
  double clahe_clip = 2.0;  // CLAHE clip limit; 0 turns CLAHE off
  int clahe_tiles = 8;      // CLAHE grid (tiles per side)

  void check() const;
  static CannyOptions from_params(const Params& params);
  Params to_params() const;
};

// BGR or grey in; CV_8UC1 out, black (0) edges on white (255).
cv::Mat canny_edges(const cv::Mat& image, const CannyOptions& options);

}  // namespace obscura
