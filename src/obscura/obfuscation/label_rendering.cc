#include "obscura/obfuscation/label_rendering.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

cv::Mat as_int_labels(const cv::Mat& labels) {
  if (labels.empty() || labels.channels() != 1) fail("label map must be a non-empty one-channel image");
  if (labels.type() == CV_32S) return labels;
  if (labels.type() != CV_8U && labels.type() != CV_16U) {
    fail("label map must be 8-bit, 16-bit or 32-bit integer, got OpenCV type {}", labels.type());
  }
  cv::Mat converted;
  labels.convertTo(converted, CV_32S);
  return converted;
}

cv::Vec3b colour_at(uint64_t seed, uint32_t value) {
  // A generator per label keeps colours independent of which labels occur.
  Random random(seed ^ (0x9e3779b97f4a7c15ULL * (static_cast<uint64_t>(value) + 1)));
  // Avoid near-black and near-white so colours never look like borders or background.
  return {static_cast<uint8_t>(32 + random.uniform_index(192)),
          static_cast<uint8_t>(32 + random.uniform_index(192)),
          static_cast<uint8_t>(32 + random.uniform_index(192))};
}

cv::Mat render_colours(const cv::Mat& labels, uint64_t seed) {
  const cv::Mat ints = as_int_labels(labels);
  double min_value = 0, max_value = 0;
  cv::minMaxLoc(ints, &min_value, &max_value);
  if (min_value < 0) fail("label map has negative labels");
  std::vector<cv::Vec3b> palette(static_cast<size_t>(max_value) + 1);
  for (size_t i = 0; i < palette.size(); ++i) palette[i] = colour_at(seed, static_cast<uint32_t>(i));
  cv::Mat out(ints.size(), CV_8UC3);
  for (int y = 0; y < ints.rows; ++y) {
    const int* in = ints.ptr<int>(y);
    cv::Vec3b* row = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < ints.cols; ++x) row[x] = palette[in[x]];
  }
  return out;
}

}  // namespace

cv::Mat render_random_colours(const cv::Mat& labels, uint64_t seed) {
  // Mixing keeps seed 0 distinct from the fixed semantic palette.
  return render_colours(labels, seed * 0xd1b54a32d192ed03ULL + 0x8bb84b93962eacc9ULL);
}

cv::Mat render_label_colours(const cv::Mat& labels) { return render_colours(labels, 0x5eed5eedULL); }

cv::Mat render_borders(const cv::Mat& labels, int thickness) {
  if (thickness < 1 || thickness > 16) fail("border thickness {} must be 1..16", thickness);
  const cv::Mat ints = as_int_labels(labels);
  const int rows = ints.rows;
  const int cols = ints.cols;
  cv::Mat out(ints.size(), CV_8UC1, cv::Scalar(255));
  for (int y = 0; y < rows; ++y) {
    const int* row = ints.ptr<int>(y);
    const int* below = y + 1 < rows ? ints.ptr<int>(y + 1) : nullptr;
    uint8_t* o = out.ptr<uint8_t>(y);
    uint8_t* o_below = below ? out.ptr<uint8_t>(y + 1) : nullptr;
    for (int x = 0; x < cols; ++x) {
      if (x + 1 < cols && row[x + 1] != row[x]) {
        o[x] = 0;
        if (thickness >= 2) o[x + 1] = 0;
      }
      if (below && below[x] != row[x]) {
        o[x] = 0;
        if (thickness >= 2) o_below[x] = 0;
      }
    }
  }
  if (thickness > 2) {
    // Black grows: erode the white background.
    const int extra = thickness - 2;
    cv::erode(out, out, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(extra + 1, extra + 1)));
  }
  return out;
}

int default_border_thickness(cv::Size size) {
  return std::clamp(static_cast<int>(std::lround(std::max(size.width, size.height) / 1000.0)), 1, 4);
}

}  // namespace obscura
