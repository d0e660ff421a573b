#pragma once

#include <opencv2/core.hpp>

#include "obscura/util/params.h"

namespace obscura {

// Gaussian blur as in the paper: kernel 41 px (sigma 6.5) or 81 px (sigma 12.5).
struct BlurOptions {
  int ksize = 81;      // odd kernel size in pixels
  double sigma = 0;    // 0: OpenCV's rule 0.3 * ((ksize - 1) / 2 - 1) + 0.8 (41 -> 6.5, 81 -> 12.5)
  // Convolve with the full kernel at full resolution. Otherwise a large blur is computed
  // at a reduced rate (area downsampling, the remaining Gaussian, bilinear upsampling,
  // with the variances of those steps subtracted): within about one grey level of the
  // full convolution and an order of magnitude faster.
  bool exact = false;

  double effective_sigma() const;
  void check() const;
  static BlurOptions from_params(const Params& params);
  Params to_params() const;
};

// BGR or grey in, same type out.
cv::Mat gaussian_blur(const cv::Mat& image, const BlurOptions& options);

}  // namespace obscura
