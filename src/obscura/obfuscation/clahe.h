#pragma once

#include <opencv2/core.hpp>

namespace obscura {

// Contrast-limited adaptive histogram equalization of an 8-bit grey image, with the
// semantics of OpenCV's cv::CLAHE (clip limit relative to a uniform histogram, excess
// redistributed evenly with a strided residual, bilinear blending of the tile mappings,
// reflect-101 padding when the tiles do not divide the image) and the same output.
//
// Faster because the four tile mappings a pixel blends are packed into one 32-bit table
// entry per grey level, so a pixel costs one table load instead of four and the blend
// vectorizes (gathers on AVX2).
// `equalized` is reused when it already has the right size and type (and must not be `grey`).
void clahe_equalize(const cv::Mat& grey, double clip_limit, int tiles_x, int tiles_y, cv::Mat& equalized);
cv::Mat clahe_equalize(const cv::Mat& grey, double clip_limit, int tiles_x, int tiles_y);

}  // namespace obscura
