#pragma once

#include <functional>
#include <vector>

#include <opencv2/core.hpp>

#include "obscura/detection/detection.h"

namespace obscura {

// Detectors run at a fixed input size (YuNet 640, NanoDet 416), so in a large photo a face
// of 30 px shrinks to 5 px and is lost. Tiling runs the detector on the whole image and on
// overlapping square tiles of `tile_size` pixels as well, each resized to the detector's
// input on its own: objects are then shrunk by input / tile_size at most.
struct TilingOptions {
  int tile_size = 0;       // tile side in image pixels; 0 or >= the long side: whole image only
  double overlap = 0.25;   // fraction of the tile side shared by neighbouring tiles
  double merge_iou = 0.5;  // same-label detections overlapping more than this are one

  void check() const;
};

// Tiles covering an image of `size`: a grid with equal steps whose tiles share at least
// `overlap` of their side and end exactly on the image's borders. Empty when tiling is off
// for this size.
std::vector<cv::Rect> detection_tiles(cv::Size size, const TilingOptions& options);

using Detect = std::function<std::vector<Detection>(const cv::Mat& image)>;

// `detect` on the whole image and on every tile, boxes and points mapped back to the image.
// Same-label detections are merged greedily by score when they overlap by more than
// merge_iou or one lies at least 80% inside the other (a fragment cut by a tile edge); the
// merged box is the union of the members' boxes and a merged text quadrilateral the
// smallest rotated rectangle around the members' corners, so no member's pixels fall
// outside it (what anonymization needs).
std::vector<Detection> detect_tiled(const cv::Mat& image, const Detect& detect, const TilingOptions& options);

}  // namespace obscura
