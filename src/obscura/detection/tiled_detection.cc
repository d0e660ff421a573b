#include "obscura/detection/tiled_detection.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "obscura/util/error.h"

namespace obscura {
namespace {

// Tile origins along one side: the fewest tiles of `tile` pixels whose step leaves at least
// `overlap` pixels shared, spread evenly from 0 to length - tile.
std::vector<int> tile_origins(int length, int tile, double overlap) {
  const double max_step = tile * (1.0 - overlap);
  const int steps = static_cast<int>(std::ceil((length - tile) / max_step - 1e-9));
  std::vector<int> origins;
  for (int i = 0; i <= steps; ++i) {
    origins.push_back(static_cast<int>(std::lround(static_cast<double>(length - tile) * i / std::max(steps, 1))));
  }
  return origins;
}

// A fragment at least this much inside another detection is part of it.
constexpr float kContained = 0.8f;

bool is_quadrilateral(const Detection& detection) { return detection.label == "text" && detection.points.size() == 4; }

Detection shifted(Detection detection, const cv::Point2f& offset) {
  detection.box.x += offset.x;
  detection.box.y += offset.y;
  for (cv::Point2f& point : detection.points) point += offset;
  return detection;
}

// One greedy pass in score order; merging can make a grown box reach detections it passed
// over, so the caller repeats passes until nothing changes.
std::vector<Detection> merge_pass(const std::vector<Detection>& detections, double merge_iou) {
  std::vector<size_t> order(detections.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return detections[a].score > detections[b].score; });
  std::vector<Detection> merged;
  for (const size_t index : order) {
    const Detection& candidate = detections[index];
    const auto same_object = [&](const Detection& kept) {
      if (kept.label != candidate.label) return false;
      const float intersection = (kept.box & candidate.box).area();
      const float union_area = kept.box.area() + candidate.box.area() - intersection;
      return (union_area > 0 && intersection > merge_iou * union_area) ||
             intersection >= kContained * std::min(kept.box.area(), candidate.box.area());
    };
    const auto kept = std::find_if(merged.begin(), merged.end(), same_object);
    if (kept == merged.end()) {
      merged.push_back(candidate);
      continue;
    }
    // The merged region covers every member, so merging never uncovers pixels.
    kept->box |= candidate.box;
    if (is_quadrilateral(*kept) && is_quadrilateral(candidate)) {
      std::vector<cv::Point2f> corners = kept->points;
      corners.insert(corners.end(), candidate.points.begin(), candidate.points.end());
      cv::Point2f enclosing[4];
      cv::minAreaRect(corners).points(enclosing);
      kept->points.assign(enclosing, enclosing + 4);
    }
  }
  return merged;
}

}  // namespace

void TilingOptions::check() const {
  if (tile_size < 0) fail("tiling: tile_size {} must be >= 0 (0: no tiling)", tile_size);
  if (tile_size > 0 && tile_size < 32) fail("tiling: tile_size {} must be 0 or >= 32 pixels", tile_size);
  if (!(overlap >= 0 && overlap <= 0.75)) fail("tiling: overlap {} must be 0..0.75", overlap);
  if (!(merge_iou > 0 && merge_iou <= 1)) fail("tiling: merge_iou {} must be in (0, 1]", merge_iou);
}

std::vector<cv::Rect> detection_tiles(cv::Size size, const TilingOptions& options) {
  options.check();
  if (options.tile_size == 0 || options.tile_size >= std::max(size.width, size.height)) return {};
  const int tile_width = std::min(options.tile_size, size.width);
  const int tile_height = std::min(options.tile_size, size.height);
  std::vector<cv::Rect> tiles;
  for (const int y : tile_origins(size.height, tile_height, options.overlap)) {
    for (const int x : tile_origins(size.width, tile_width, options.overlap)) {
      tiles.emplace_back(x, y, tile_width, tile_height);
    }
  }
  return tiles;
}

std::vector<Detection> detect_tiled(const cv::Mat& image, const Detect& detect, const TilingOptions& options) {
  const std::vector<cv::Rect> tiles = detection_tiles(image.size(), options);
  std::vector<Detection> found = detect(image);
  if (tiles.empty()) return found;
  for (const cv::Rect& tile : tiles) {
    for (Detection& detection : detect(image(tile))) {
      found.push_back(
          shifted(std::move(detection), cv::Point2f(static_cast<float>(tile.x), static_cast<float>(tile.y))));
    }
  }

  // Repeat passes until one merges nothing.
  std::vector<Detection> merged = merge_pass(found, options.merge_iou);
  for (size_t count = found.size(); merged.size() < count;) {
    count = merged.size();
    merged = merge_pass(merged, options.merge_iou);
  }
  return merged;
}

}  // namespace obscura
