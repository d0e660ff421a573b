#pragma once

#include <opencv2/core.hpp>

#include "obscura/util/params.h"

namespace obscura {

// Pixelization as in the paper: area downsampling to 1/factor of the size (10 or 20),
// then nearest-neighbour upsampling back to the input size.
struct PixelizeOptions {
  int factor = 20;

  void check() const;
  static PixelizeOptions from_params(const Params& params);
  Params to_params() const;
};

cv::Mat pixelize(const cv::Mat& image, const PixelizeOptions& options);

}  // namespace obscura
