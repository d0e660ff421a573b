#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace obscura {

// Seeded flooding on a colour gradient (Meyer's watershed without lines), the primitive
// behind the segmenter's superpixels and its placement of borders at the input's
// resolution.

struct LabImage {
  cv::Mat lab;       // CV_32FC3, smoothed CIELAB
  cv::Mat gradient;  // CV_32FC1, colour gradient magnitude (Lab units per pixel)
};

// 8-bit BGR in; CIELAB smoothed by a Gaussian of `smoothing` px (0: none) and the
// magnitude of its Sobel gradient over the three channels.
LabImage lab_and_gradient(const cv::Mat& bgr, double smoothing);

// The gradient quantised to the flooding's levels, one per pixel in raster order.
std::vector<uint16_t> flooding_levels(const cv::Mat& gradient);

// The same levels as flooding_levels(lab_and_gradient(bgr, smoothing).gradient), computed
// in strips of rows: the full-resolution float images would be ~50 bytes per pixel, and
// fresh allocations that large cost more in page faults than the filtering itself. Each
// strip carries a margin wider than the Gaussian's and the Sobel kernel's reach, so its
// inner rows see exactly the pixels they would in the whole image.
std::vector<uint16_t> flooding_levels_by_strips(const cv::Mat& bgr, double smoothing);

// When a seed starts flooding: at its own gradient level (superpixel seeds, which sit at
// their cell's lowest gradient), or at once, before any other pixel (seeds that are
// whole regions, whose pixels may lie on a ridge).
enum class SeedStart { at_own_level, at_once };

// Seeded flooding (Meyer's watershed without lines): the `seeds`, labelled pixels, are
// queued in the order given, and unlabelled (< 0) pixels are claimed in order of
// increasing gradient, so floods meet on gradient ridges. A bucket queue over the
// quantised gradient keeps it linear.
// `level` is flooding_levels() of the image `labels` covers (CV_32S, < 0: unclaimed).
void flood(const std::vector<uint16_t>& level, const std::vector<int>& seeds, SeedStart start, cv::Mat& labels);

}  // namespace obscura
