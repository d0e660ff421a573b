#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace obscura {

// Canny edges of an 8-bit grey image with the 3x3 Sobel operator and the L1 gradient
// magnitude |dx| + |dy|: non-maximum suppression along the gradient direction quantized to
// four directions, then hysteresis (8-connected) between floor(low) and floor(high).
// Same edges as cv::Canny(image, edges, low, high, 3, false), written for one thread: the
// gradient, magnitude and suppression of a row run branch-free and vectorize (AVX2 where
// the CPU has it), rows stream through a three-row ring, and the edge map is written
// directly in the requested colours, so no separate inversion pass is needed.
cv::Mat canny_edges_l1(const cv::Mat& grey, double low, double high, uint8_t edge_value = 255,
                       uint8_t background_value = 0);

}  // namespace obscura
