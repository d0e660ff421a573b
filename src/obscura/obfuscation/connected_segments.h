#pragma once

#include <opencv2/core.hpp>

namespace obscura {

// Splits every label of an integer label map (CV_8U, CV_16U or CV_32S) into its
// 4-connected components and numbers them 0..n-1 in raster order of their first pixel.
// Returns CV_32S; `count` receives n when given.
cv::Mat relabel_connected(const cv::Mat& labels, int* count = nullptr);

// The number of distinct segments in a map produced by relabel_connected (max + 1).
int segment_count(const cv::Mat& labels);

}  // namespace obscura
