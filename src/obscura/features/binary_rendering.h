#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace obscura {

// How an image is rendered before keypoints are detected on it. Two-valued images
// (segment borders, edge maps) give detectors little to work with: thin lines of constant
// width, flat areas between them, and corners that move by a pixel when a border does. A
// truncated distance transform turns each line into a valley and each region into a
// hill whose shape follows the region's outline, so blob detectors respond at region
// centres and junctions at scales tied to the geometry rather than to the line width.
// Query and map must be rendered alike; the rendering is part of the extractor's
// signature, which a map stores.
enum class BinaryRendering {
  kNone,      // extract on the image as it is
  kDistance,  // truncated distance to the nearest ink pixel
  kAuto,      // kDistance for two-valued images (every pixel 0 or 255), else kNone
  // Truncated distance to the nearest boundary between pixels of different grey value:
  // for label masks (regions of constant colour), whose boundaries are the borders.
  kBoundaries,
};

BinaryRendering parse_binary_rendering(const std::string& name);  // "none" | "distance" | "auto" | "boundaries"
std::string binary_rendering_name(BinaryRendering rendering);

struct BinaryRenderingOptions {
  BinaryRendering mode = BinaryRendering::kNone;
  // Distances saturate at this fraction of the image's longer side: far enough for hills
  // over typical segments, near enough that the rendering stays local.
  double range = 0.01;

  void check() const;
};

// `gray` rendered for extraction: itself for kNone (or kAuto on images that are not
// two-valued); otherwise 8-bit grey, 0 on ink and rising linearly with the distance to the
// nearest ink pixel up to 255 at options.range. Ink is the less frequent of the two sides
// of mid-grey, so black-on-white and white-on-black drawings render alike; for
// kBoundaries it is every pixel whose right or lower neighbour differs from it. An image
// without ink renders flat.
cv::Mat render_for_extraction(const cv::Mat& gray, const BinaryRenderingOptions& options);

}  // namespace obscura
