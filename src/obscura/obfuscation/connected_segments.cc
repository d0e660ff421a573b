#include "obscura/obfuscation/connected_segments.h"

#include <numeric>
#include <vector>

#include "obscura/util/error.h"

namespace obscura {
namespace {

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

template <typename T>
cv::Mat relabel_typed(const cv::Mat& labels, int* count) {
  const int rows = labels.rows;
  const int cols = labels.cols;
  // Two-pass union-find labelling on equal values.
  cv::Mat provisional(rows, cols, CV_32S);
  std::vector<int> parent;
  parent.reserve(1024);
  for (int y = 0; y < rows; ++y) {
    const T* row = labels.ptr<T>(y);
    const T* above = y > 0 ? labels.ptr<T>(y - 1) : nullptr;
    int* out = provisional.ptr<int>(y);
    const int* out_above = y > 0 ? provisional.ptr<int>(y - 1) : nullptr;
    for (int x = 0; x < cols; ++x) {
      const bool same_left = x > 0 && row[x - 1] == row[x];
      const bool same_up = above && above[x] == row[x];
      if (same_left && same_up) {
        const int a = find_root(parent, out[x - 1]);
        const int b = find_root(parent, out_above[x]);
        out[x] = a;
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
      } else if (same_left) {
        out[x] = out[x - 1];
      } else if (same_up) {
        out[x] = out_above[x];
      } else {
        out[x] = static_cast<int>(parent.size());
        parent.push_back(out[x]);
      }
    }
  }
  // Final ids in raster order of the first pixel: roots are always the smallest
  // provisional id of their set, and provisional ids grow in raster order.
  std::vector<int> final_id(parent.size(), -1);
  int next = 0;
  for (size_t i = 0; i < parent.size(); ++i) {
    const int root = find_root(parent, static_cast<int>(i));
    if (final_id[root] < 0) final_id[root] = next++;
    final_id[i] = final_id[root];
  }
  for (int y = 0; y < rows; ++y) {
    int* out = provisional.ptr<int>(y);
    for (int x = 0; x < cols; ++x) out[x] = final_id[out[x]];
  }
  if (count) *count = next;
  return provisional;
}

}  // namespace

cv::Mat relabel_connected(const cv::Mat& labels, int* count) {
  if (labels.empty()) fail("label map is empty");
  if (labels.channels() != 1) fail("label map must have one channel, got {}", labels.channels());
  switch (labels.depth()) {
    case CV_8U: return relabel_typed<uint8_t>(labels, count);
    case CV_16U: return relabel_typed<uint16_t>(labels, count);
    case CV_32S: return relabel_typed<int32_t>(labels, count);
    default: fail("label map must be 8-bit, 16-bit or 32-bit integer, got OpenCV depth {}", labels.depth());
  }
}

int segment_count(const cv::Mat& labels) {
  double max_value = -1;
  cv::minMaxLoc(labels, nullptr, &max_value);
  return static_cast<int>(max_value) + 1;
}

}  // namespace obscura
