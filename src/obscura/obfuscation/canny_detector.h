#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace obscura {

struct CannyEdgeOptions {
  double low = 100;  // hysteresis thresholds on |dx| + |dy|, floored
  double high = 200;
  // Smooth with the 3x3 Gaussian first ([1 2 1] x [1 2 1] / 16, rounded, reflect-101
  // borders: what cv::GaussianBlur(ksize 3x3, sigma 0) gives for 8-bit images), computed row
  // by row inside the detector instead of as a separate pass over the image.
  bool gaussian_3x3 = false;
  uint8_t edge_value = 255;
  uint8_t background_value = 0;
};

// Canny edges of an 8-bit grey image with the 3x3 Sobel operator and the L1 gradient
// magnitude |dx| + |dy|: non-maximum suppression along the gradient direction quantized to
// four directions, then hysteresis (8-connected) between floor(low) and floor(high).
// Same edges as cv::Canny(image, edges, low, high, 3, false) (after cv::GaussianBlur with
// `gaussian_3x3`), written for one thread: smoothing, gradient, magnitude and suppression
// of a row run branch-free and vectorize (AVX2 where the CPU has it), rows stream through a
// three-row ring, and the edge map is written directly in the requested colours, so no
// separate smoothing or inversion pass is needed.
cv::Mat canny_edges_l1(const cv::Mat& grey, const CannyEdgeOptions& options);

}  // namespace obscura
