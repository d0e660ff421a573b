#include "obscura/obfuscation/text_filter.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <opencv2/imgproc.hpp>

#include "obscura/util/error.h"

namespace obscura {
namespace {

template <typename T>
void fill_typed(cv::Mat& labels, const cv::Mat& region_ids, int regions) {
  std::vector<std::unordered_map<T, int>> votes(regions);
  for (int y = 0; y < labels.rows; ++y) {
    const T* l = labels.ptr<T>(y);
    const int* r = region_ids.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (r[x] > 0) ++votes[r[x] - 1][l[x]];
    }
  }
  std::vector<T> winner(regions);
  for (int k = 0; k < regions; ++k) {
    int best = -1;
    for (const auto& [label, count] : votes[k]) {
      // Ties go to the smaller label, so the result does not depend on hash order.
      if (count > best || (count == best && label < winner[k])) {
        best = count;
        winner[k] = label;
      }
    }
  }
  for (int y = 0; y < labels.rows; ++y) {
    T* l = labels.ptr<T>(y);
    const int* r = region_ids.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (r[x] > 0) l[x] = winner[r[x] - 1];
    }
  }
}

}  // namespace

cv::Mat fill_text_regions(cv::Mat& labels, const std::vector<Detection>& text, int grow) {
  if (text.empty()) return {};
  const cv::Mat mask = detection_mask(text, labels.size(), grow);
  // Overlapping text lines form one region.
  cv::Mat region_ids;
  const int regions = cv::connectedComponents(mask, region_ids, 8, CV_32S) - 1;
  if (regions <= 0) return {};
  switch (labels.type()) {
    case CV_8UC1: fill_typed<uint8_t>(labels, region_ids, regions); break;
    case CV_16UC1: fill_typed<uint16_t>(labels, region_ids, regions); break;
    case CV_32SC1: fill_typed<int32_t>(labels, region_ids, regions); break;
    default: fail("text filter: label map must be 8, 16 or 32-bit integer");
  }
  return mask;
}

int text_filter_margin(cv::Size size) {
  return std::max(2, static_cast<int>(std::lround(0.005 * std::max(size.width, size.height))));
}

}  // namespace obscura
