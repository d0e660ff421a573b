#include "obscura/obfuscation/watershed.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include <opencv2/imgproc.hpp>

namespace obscura {
namespace {

constexpr int kFloodingLevels = 2048;

// OpenCV 4.6 fills its CIELAB tables on the first conversion, unguarded: two threads
// converting their first images at once both fill them, and one set leaks (the sanitizer
// suite's LeakSanitizer found 4.6 MB of them, from obfuscate_batch's threads). Converting
// one pixel once, before any thread can, fills them exactly once.
void fill_opencv_lab_tables_once() {
  static std::once_flag filled;
  std::call_once(filled, [] {
    cv::Mat lab;
    cv::cvtColor(cv::Mat(1, 1, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5)), lab, cv::COLOR_BGR2Lab);
  });
}

uint16_t flooding_level(float gradient) {
  constexpr float kQuantum = 16.0f;  // levels per Lab unit per pixel
  return static_cast<uint16_t>(std::min(gradient * kQuantum, static_cast<float>(kFloodingLevels - 1)));
}

}  // namespace

LabImage lab_and_gradient(const cv::Mat& bgr, double smoothing) {
  LabImage out;
  cv::Mat as_float;
  bgr.convertTo(as_float, CV_32FC3, 1.0 / 255.0);
  fill_opencv_lab_tables_once();
  cv::cvtColor(as_float, out.lab, cv::COLOR_BGR2Lab);
  if (smoothing > 0) cv::GaussianBlur(out.lab, out.lab, cv::Size(), smoothing, smoothing, cv::BORDER_REFLECT_101);
  cv::Mat dx, dy;
  cv::Sobel(out.lab, dx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0, cv::BORDER_REFLECT_101);
  cv::Sobel(out.lab, dy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0, cv::BORDER_REFLECT_101);
  out.gradient.create(bgr.size(), CV_32FC1);
  for (int y = 0; y < bgr.rows; ++y) {
    const float* gx = dx.ptr<float>(y);
    const float* gy = dy.ptr<float>(y);
    float* g = out.gradient.ptr<float>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      float sum = 0;
      for (int c = 0; c < 3; ++c) sum += gx[3 * x + c] * gx[3 * x + c] + gy[3 * x + c] * gy[3 * x + c];
      g[x] = std::sqrt(sum);
    }
  }
  return out;
}

std::vector<uint16_t> flooding_levels(const cv::Mat& gradient) {
  std::vector<uint16_t> level(gradient.total());
  for (int y = 0; y < gradient.rows; ++y) {
    const float* g = gradient.ptr<float>(y);
    for (int x = 0; x < gradient.cols; ++x) level[static_cast<size_t>(y) * gradient.cols + x] = flooding_level(g[x]);
  }
  return level;
}

std::vector<uint16_t> flooding_levels_by_strips(const cv::Mat& bgr, double smoothing) {
  constexpr int kStripRows = 64;
  const int margin = static_cast<int>(std::ceil(4 * smoothing)) + 2;
  std::vector<uint16_t> level(bgr.total());
  for (int y0 = 0; y0 < bgr.rows; y0 += kStripRows) {
    const int y1 = std::min(bgr.rows, y0 + kStripRows);
    const int top = std::max(0, y0 - margin);
    const int bottom = std::min(bgr.rows, y1 + margin);
    const cv::Mat gradient = lab_and_gradient(bgr.rowRange(top, bottom), smoothing).gradient;
    for (int y = y0; y < y1; ++y) {
      const float* g = gradient.ptr<float>(y - top);
      for (int x = 0; x < bgr.cols; ++x) level[static_cast<size_t>(y) * bgr.cols + x] = flooding_level(g[x]);
    }
  }
  return level;
}

void flood(const std::vector<uint16_t>& level, const std::vector<int>& seeds, SeedStart start, cv::Mat& labels) {
  const int rows = labels.rows;
  const int cols = labels.cols;
  int* label = labels.ptr<int>();
  std::vector<std::vector<int>> buckets(kFloodingLevels);
  for (const int i : seeds) buckets[start == SeedStart::at_once ? 0 : level[i]].push_back(i);
  for (int current = 0; current < kFloodingLevels; ++current) {
    std::vector<int>& bucket = buckets[current];
    // Pushes at the current level append to this bucket while it is being read.
    for (size_t k = 0; k < bucket.size(); ++k) {
      const int i = bucket[k];
      const int y = i / cols;
      const int x = i - y * cols;
      const int neighbours[4] = {x > 0 ? i - 1 : -1, x + 1 < cols ? i + 1 : -1, y > 0 ? i - cols : -1,
                                 y + 1 < rows ? i + cols : -1};
      for (const int n : neighbours) {
        if (n < 0 || label[n] >= 0) continue;
        label[n] = label[i];
        buckets[std::max<int>(level[n], current)].push_back(n);
      }
    }
    std::vector<int>().swap(bucket);
  }
}

}  // namespace obscura
