#include "obscura/obfuscation/canny_detector.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <vector>

#include "obscura/util/error.h"

namespace obscura {
namespace {

// Hysteresis classes; the edge map keeps 1 on a one-pixel frame so tracking never leaves it.
constexpr uint8_t kWeak = 0, kNotEdge = 1, kEdge = 2;

// Sobel derivatives and L1 magnitude of one row from three source rows padded by one
// replicated pixel on each side (index 0 is the pixel left of column 0).
[[gnu::target_clones("avx2", "default")]] void gradient_row(const uint8_t* __restrict above,
                                                            const uint8_t* __restrict centre,
                                                            const uint8_t* __restrict below, int width,
                                                            int16_t* __restrict dx, int16_t* __restrict dy,
                                                            int16_t* __restrict magnitude) {
  for (int x = 0; x < width; ++x) {
    const int gx = (above[x + 2] - above[x]) + 2 * (centre[x + 2] - centre[x]) + (below[x + 2] - below[x]);
    const int gy = (below[x] + 2 * below[x + 1] + below[x + 2]) - (above[x] + 2 * above[x + 1] + above[x + 2]);
    dx[x] = static_cast<int16_t>(gx);
    dy[x] = static_cast<int16_t>(gy);
    magnitude[x] = static_cast<int16_t>(std::abs(gx) + std::abs(gy));
  }
}

// Non-maximum suppression of one row into the hysteresis classes of its edge-map row.
// Magnitude rows are padded with a zero on each side. The direction test compares |dy| with
// |dx| tan(22.5°) and |dx| tan(67.5°) in 15-bit fixed point; ties are broken towards the
// right/lower neighbour as in OpenCV so edges come out identical. Selections are written as
// masks so the loop has no branches and vectorizes.
[[gnu::target_clones("avx2", "default")]] void suppress_row(const int16_t* __restrict previous,
                                                            const int16_t* __restrict current,
                                                            const int16_t* __restrict next,
                                                            const int16_t* __restrict dx, const int16_t* __restrict dy,
                                                            int width, int low, int high, uint8_t* __restrict map_row) {
  constexpr int kShift = 15;
  constexpr int kTan22 = 13573;  // round(tan(22.5°) * 2^15)
  for (int x = 0; x < width; ++x) {
    const int m = current[x + 1];
    const int gx = dx[x], gy = dy[x];
    const int ax = std::abs(gx);
    const int ay_shifted = std::abs(gy) << kShift;
    const int tan22 = ax * kTan22;
    const int tan67 = tan22 + (ax << (kShift + 1));
    const int same_sign = (gx ^ gy) >= 0;
    const int before_left = previous[x], before_right = previous[x + 2];
    const int after_left = next[x], after_right = next[x + 2];
    const int diagonal_before = same_sign ? before_left : before_right;
    const int diagonal_after = same_sign ? after_right : after_left;
    const int horizontal_max = (m > current[x]) & (m >= current[x + 2]);
    const int vertical_max = (m > previous[x + 1]) & (m >= next[x + 1]);
    const int diagonal_max = (m > diagonal_before) & (m > diagonal_after);
    const int horizontal = ay_shifted < tan22;
    const int vertical = (ay_shifted > tan67) & !horizontal;
    const int diagonal = !(horizontal | vertical);
    const int candidate =
        ((horizontal & horizontal_max) | (vertical & vertical_max) | (diagonal & diagonal_max)) & (m > low);
    const int strong = candidate & (m > high);
    map_row[x] = static_cast<uint8_t>(kNotEdge - candidate + 2 * strong);
  }
}

// One row of the 3x3 Gaussian from its three source rows (reflect-101 across the top and
// bottom is the caller's choice of rows): column sums [1 2 1], reflected at both ends, then
// [1 2 1] across, (sum + 8) / 16 in integers, as OpenCV's fixed-point 8-bit path rounds.
[[gnu::target_clones("avx2", "default")]] void gaussian_row(const uint8_t* __restrict above,
                                                            const uint8_t* __restrict centre,
                                                            const uint8_t* __restrict below, int width,
                                                            uint16_t* __restrict column_sums,
                                                            uint8_t* __restrict target) {
  for (int x = 0; x < width; ++x) {
    column_sums[x + 1] = static_cast<uint16_t>(above[x] + 2 * centre[x] + below[x]);
  }
  column_sums[0] = column_sums[width > 1 ? 2 : 1];
  column_sums[width + 1] = column_sums[width > 1 ? width - 1 : 1];
  for (int x = 0; x < width; ++x) {
    target[x] = static_cast<uint8_t>((column_sums[x] + 2 * column_sums[x + 1] + column_sums[x + 2] + 8) >> 4);
  }
}

[[gnu::target_clones("avx2", "default")]] void paint_row(const uint8_t* __restrict map, int width, uint8_t edge_value,
                                                         uint8_t background_value, uint8_t* __restrict target) {
  for (int x = 0; x < width; ++x) target[x] = map[x] == kEdge ? edge_value : background_value;
}

}  // namespace

cv::Mat canny_edges_l1(const cv::Mat& grey, const CannyEdgeOptions& options) {
  const double low = options.low, high = options.high;
  if (grey.empty() || grey.type() != CV_8UC1) fail("canny: expected a non-empty 8-bit grey image");
  if (!(low >= 0 && high >= low)) fail("canny: thresholds must satisfy 0 <= low <= high (got {}, {})", low, high);
  const int low_threshold = static_cast<int>(std::floor(low));
  const int high_threshold = static_cast<int>(std::floor(high));
  const int width = grey.cols, height = grey.rows;
  const size_t map_step = static_cast<size_t>(width) + 2;

  // Ring of three source rows padded by replication, three gradient rows, and magnitude rows
  // padded with zeros; rows outside the image have zero magnitude.
  // The buffers are kept per thread: allocating a fresh edge map for every image costs more
  // in page faults than the suppression itself.
  thread_local std::vector<uint8_t> source_rows, map;
  thread_local std::vector<uint16_t> column_sums;
  thread_local std::vector<int16_t> dx_rows, dy_rows, magnitude_rows;
  thread_local std::vector<uint8_t*> stack;
  source_rows.resize(3 * map_step);
  if (options.gaussian_3x3) column_sums.resize(map_step);
  dx_rows.resize(3 * static_cast<size_t>(width));
  dy_rows.resize(3 * static_cast<size_t>(width));
  magnitude_rows.assign(4 * map_step, 0);
  const int16_t* zero_magnitude = magnitude_rows.data() + 3 * map_step;
  // Suppression writes every interior pixel; only the frame needs its class here.
  map.resize(map_step * (static_cast<size_t>(height) + 2));
  std::memset(map.data(), kNotEdge, map_step);
  std::memset(map.data() + (static_cast<size_t>(height) + 1) * map_step, kNotEdge, map_step);
  for (int y = 1; y <= height; ++y) {
    map[static_cast<size_t>(y) * map_step] = kNotEdge;
    map[static_cast<size_t>(y) * map_step + width + 1] = kNotEdge;
  }
  stack.clear();

  const auto padded_source = [&](int y) {
    uint8_t* row = source_rows.data() + static_cast<size_t>(y % 3) * map_step;
    if (options.gaussian_3x3) {
      const auto reflected = [&](int r) {
        return grey.ptr<uint8_t>(r < 0 ? std::min(1, height - 1) : r >= height ? std::max(height - 2, 0) : r);
      };
      gaussian_row(reflected(y - 1), grey.ptr<uint8_t>(y), reflected(y + 1), width, column_sums.data(), row + 1);
    } else {
      std::memcpy(row + 1, grey.ptr<uint8_t>(y), width);
    }
    row[0] = row[1];
    row[width + 1] = row[width];
  };
  const auto source_row = [&](int y) {
    return source_rows.data() + static_cast<size_t>(std::clamp(y, 0, height - 1) % 3) * map_step;
  };
  const auto magnitude_row = [&](int y) -> const int16_t* {
    if (y < 0 || y >= height) return zero_magnitude;
    return magnitude_rows.data() + static_cast<size_t>(y % 3) * map_step;
  };
  const auto compute_gradient = [&](int y) {
    const size_t slot = static_cast<size_t>(y % 3);
    gradient_row(source_row(y - 1), source_row(y), source_row(y + 1), width, dx_rows.data() + slot * width,
                 dy_rows.data() + slot * width, magnitude_rows.data() + slot * map_step + 1);
  };

  padded_source(0);
  if (height > 1) padded_source(1);
  compute_gradient(0);
  for (int y = 0; y < height; ++y) {
    // Row y + 2 takes the slot of row y - 1, which row y + 1's gradient no longer needs.
    if (y + 2 < height) padded_source(y + 2);
    if (y + 1 < height) compute_gradient(y + 1);
    const size_t slot = static_cast<size_t>(y % 3);
    uint8_t* map_row = map.data() + (static_cast<size_t>(y) + 1) * map_step + 1;
    suppress_row(magnitude_row(y - 1), magnitude_row(y), magnitude_row(y + 1), dx_rows.data() + slot * width,
                 dy_rows.data() + slot * width, width, low_threshold, high_threshold, map_row);
    // Strong pixels are sparse: test eight classes at a time for the bit only kEdge has.
    static_assert(kEdge == 2 && kWeak == 0 && kNotEdge == 1);
    int x = 0;
    for (; x + 8 <= width; x += 8) {
      uint64_t block;
      std::memcpy(&block, map_row + x, 8);
      uint64_t strong = block & 0x0202020202020202ull;
      while (strong != 0) {
        stack.push_back(map_row + x + std::countr_zero(strong) / 8);
        strong &= strong - 1;
      }
    }
    for (; x < width; ++x) {
      if (map_row[x] == kEdge) stack.push_back(map_row + x);
    }
  }

  // Hysteresis: grow strong pixels through 8-connected weak ones.
  const ptrdiff_t step = static_cast<ptrdiff_t>(map_step);
  const ptrdiff_t neighbours[8] = {-step - 1, -step, -step + 1, -1, 1, step - 1, step, step + 1};
  while (!stack.empty()) {
    uint8_t* pixel = stack.back();
    stack.pop_back();
    for (const ptrdiff_t offset : neighbours) {
      uint8_t* neighbour = pixel + offset;
      if (*neighbour == kWeak) {
        *neighbour = kEdge;
        stack.push_back(neighbour);
      }
    }
  }

  cv::Mat edges(grey.size(), CV_8UC1);
  for (int y = 0; y < height; ++y) {
    paint_row(map.data() + (static_cast<size_t>(y) + 1) * map_step + 1, width, options.edge_value,
              options.background_value, edges.ptr<uint8_t>(y));
  }
  return edges;
}

}  // namespace obscura
