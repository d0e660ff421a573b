#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace obscura {

// Renderings of a label map (CV_32S, or CV_8U / CV_16U class maps) at its own size.

// Each label a colour from a generator seeded by `seed`: nothing about the image's
// content survives in the colours, and two seeds give unrelated colourings.
cv::Mat render_random_colours(const cv::Mat& labels, uint64_t seed);

// A fixed colour per label value (the same in every image), for semantic class maps.
cv::Mat render_label_colours(const cv::Mat& labels);

// Segment outlines, black (0) on white (255), CV_8UC1. thickness 1 marks the pixel on
// one side of each boundary (left / upper), 2 both sides, more dilates further.
cv::Mat render_borders(const cv::Mat& labels, int thickness);

// The default border thickness for an image: about 1 px per 1000 px of the long side,
// so borders look alike at every resolution.
int default_border_thickness(cv::Size size);

}  // namespace obscura
