#include "obscura/features/binary_rendering.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/util/error.h"

namespace obscura {

BinaryRendering parse_binary_rendering(const std::string& name) {
  if (name == "none") return BinaryRendering::kNone;
  if (name == "distance") return BinaryRendering::kDistance;
  if (name == "auto") return BinaryRendering::kAuto;
  if (name == "boundaries") return BinaryRendering::kBoundaries;
  fail("render: expected none, distance, auto or boundaries, got '{}'", name);
}

std::string binary_rendering_name(BinaryRendering rendering) {
  switch (rendering) {
    case BinaryRendering::kNone: return "none";
    case BinaryRendering::kDistance: return "distance";
    case BinaryRendering::kAuto: return "auto";
    case BinaryRendering::kBoundaries: return "boundaries";
  }
  return "?";
}

void BinaryRenderingOptions::check() const {
  if (!(range > 0 && range <= 1)) fail("render_range: expected a fraction of the image size in (0, 1], got {}", range);
}

cv::Mat render_for_extraction(const cv::Mat& gray, const BinaryRenderingOptions& options) {
  options.check();
  CV_Assert(gray.type() == CV_8UC1);
  if (options.mode == BinaryRendering::kNone || gray.empty()) return gray;
  if (options.mode == BinaryRendering::kAuto && !is_two_valued(gray)) return gray;

  // distanceTransform measures the distance to the nearest zero pixel: ink must be 0.
  cv::Mat not_ink;
  if (options.mode == BinaryRendering::kBoundaries) {
    cv::Mat boundary(gray.size(), CV_8UC1, cv::Scalar(0));
    const cv::Rect left(0, 0, gray.cols - 1, gray.rows), right(1, 0, gray.cols - 1, gray.rows);
    const cv::Rect top(0, 0, gray.cols, gray.rows - 1), bottom(0, 1, gray.cols, gray.rows - 1);
    if (gray.cols > 1) {
      cv::Mat roi = boundary(left);
      cv::bitwise_or(roi, gray(left) != gray(right), roi);
    }
    if (gray.rows > 1) {
      cv::Mat roi = boundary(top);
      cv::bitwise_or(roi, gray(top) != gray(bottom), roi);
    }
    not_ink = ~boundary;
  } else {
    const cv::Mat dark = gray < 128;
    const bool ink_is_dark = 2 * cv::countNonZero(dark) <= static_cast<int>(gray.total());
    not_ink = ink_is_dark ? ~dark : dark;
  }
  if (cv::countNonZero(not_ink) == static_cast<int>(gray.total())) {
    return cv::Mat(gray.size(), CV_8UC1, cv::Scalar(255));
  }

  cv::Mat distance;
  cv::distanceTransform(not_ink, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  const double saturation = std::max(1.0, options.range * std::max(gray.cols, gray.rows));
  cv::Mat rendered;
  distance.convertTo(rendered, CV_8U, 255.0 / saturation);  // saturates at 255
  return rendered;
}

}  // namespace obscura
