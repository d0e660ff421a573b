#pragma once

#include <string_view>

#include <opencv2/core.hpp>

namespace obscura {

// Whole-image segmentation without semantics, the classical stand-in for SAM's automatic
// masks. Built for REPEATABILITY across views rather than looks, because localization
// matches the segment borders of a query against those of references taken elsewhere:
//  - it runs at a working resolution fixed relative to the image (the long side), so the
//    same scene at another resolution segments alike;
//  - the borders are then placed again on the input's own gradient, so they are as
//    precise as the image and not as the working grid (input_resolution_borders);
//  - boundaries come from a watershed of the colour gradient, so they sit on image
//    edges, not on a grid (SLIC) or wherever a greedy merge stopped (graph cuts);
//  - regions are merged hierarchically, weakest boundary first, by a cost mixing the mean
//    gradient along the shared boundary and the difference of the regions' mean colours,
//    so only boundaries with real contrast survive and gradual shading does not split
//    regions;
//  - thresholds are in CIELAB units and areas in fractions of the image, not pixels.
enum class Granularity { coarse, fine };
Granularity parse_granularity(std::string_view name);  // "coarse" | "fine"
std::string_view granularity_name(Granularity granularity);

struct SegmenterOptions {
  int working_size = 768;        // long side of the image the segmentation runs on, px
  double smoothing = 1.0;        // Gaussian sigma before the gradient, working px
  int seed_spacing = 6;          // watershed seed grid, working px
  double merge_threshold = 8.0;  // merge while the cheapest boundary costs less (CIELAB units)
  double colour_weight = 0.25;   // share of the region-colour difference in the cost
  double min_area = 0.0004;      // smaller segments join a neighbour; fraction of the image
  bool input_resolution_borders = true;  // borders placed again on the input's own gradient
  void check() const;

  static SegmenterOptions preset(Granularity granularity);
};

// BGR (or grey) in; CV_32S labels 0..n-1 at the input size, each segment 4-connected,
// numbered in raster order of its first pixel. Deterministic; no randomness.
cv::Mat segment_image(const cv::Mat& image, const SegmenterOptions& options);

}  // namespace obscura
