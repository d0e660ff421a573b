#include "obscura/obfuscation/clahe.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "obscura/util/error.h"

namespace obscura {
namespace {

constexpr int kLevels = 256;

using TileLut = std::array<uint8_t, kLevels>;

// Histogram of one tile; four interleaved partial histograms keep runs of equal grey
// levels from serializing on one counter.
std::array<int, kLevels> tile_histogram(const cv::Mat& image, const cv::Rect& tile) {
  std::array<std::array<int, kLevels>, 4> partial{};
  for (int y = tile.y; y < tile.y + tile.height; ++y) {
    const uint8_t* row = image.ptr<uint8_t>(y) + tile.x;
    int x = 0;
    for (; x + 4 <= tile.width; x += 4) {
      ++partial[0][row[x]];
      ++partial[1][row[x + 1]];
      ++partial[2][row[x + 2]];
      ++partial[3][row[x + 3]];
    }
    for (; x < tile.width; ++x) ++partial[0][row[x]];
  }
  std::array<int, kLevels> histogram;
  for (int level = 0; level < kLevels; ++level) {
    histogram[level] = partial[0][level] + partial[1][level] + partial[2][level] + partial[3][level];
  }
  return histogram;
}

TileLut tile_mapping(std::array<int, kLevels> histogram, int clip, int tile_pixels) {
  if (clip > 0) {
    int clipped = 0;
    for (int& count : histogram) {
      if (count > clip) {
        clipped += count - clip;
        count = clip;
      }
    }
    const int batch = clipped / kLevels;
    int residual = clipped - batch * kLevels;
    for (int& count : histogram) count += batch;
    if (residual > 0) {
      const int step = std::max(kLevels / residual, 1);
      for (int level = 0; level < kLevels && residual > 0; level += step, --residual) ++histogram[level];
    }
  }
  const float scale = static_cast<float>(kLevels - 1) / static_cast<float>(tile_pixels);
  TileLut lut;
  int sum = 0;
  for (int level = 0; level < kLevels; ++level) {
    sum += histogram[level];
    const long value = std::lrint(static_cast<float>(sum) * scale);
    lut[level] = static_cast<uint8_t>(std::clamp<long>(value, 0, 255));
  }
  return lut;
}

// Blends one row. `packed` holds, per run of columns sharing a tile pair, 256 entries of
// the four mappings (top-left, top-right, bottom-left, bottom-right bytes); `column_run`
// selects the run and `weight_right` the horizontal weight of each column. The arithmetic
// and its order match OpenCV's so results are identical.
[[gnu::target_clones("avx2", "default")]] void blend_row(const uint8_t* __restrict source, uint8_t* __restrict target,
                                                         int width, const uint32_t* __restrict packed,
                                                         const int* __restrict column_offset,
                                                         const float* __restrict weight_right, float weight_bottom) {
  const float weight_top = 1.0f - weight_bottom;
  for (int x = 0; x < width; ++x) {
    const uint32_t entry = packed[column_offset[x] + source[x]];
    const float right = weight_right[x];
    const float left = 1.0f - right;
    const float top = static_cast<float>(entry & 0xff) * left + static_cast<float>((entry >> 8) & 0xff) * right;
    const float bottom = static_cast<float>((entry >> 16) & 0xff) * left + static_cast<float>(entry >> 24) * right;
    const float value = top * weight_top + bottom * weight_bottom;
    // Round half to even like cvRound, by the float-addition trick so it vectorizes; the
    // blend stays within 0..255.
    constexpr float kRoundingShift = 0x1.8p23f;
    target[x] = static_cast<uint8_t>(static_cast<int>((value + kRoundingShift) - kRoundingShift));
  }
}

}  // namespace

void clahe_equalize(const cv::Mat& grey, double clip_limit, int tiles_x, int tiles_y, cv::Mat& equalized) {
  if (grey.empty() || grey.type() != CV_8UC1) fail("clahe: expected a non-empty 8-bit grey image");
  if (tiles_x < 1 || tiles_y < 1) fail("clahe: tiles must be >= 1 (got {}x{})", tiles_x, tiles_y);
  if (!(clip_limit >= 0)) fail("clahe: clip limit {} must be >= 0", clip_limit);
  if (equalized.data == grey.data) fail("clahe: the output must not share the input's pixels");

  // Tiles of equal size over an image padded (reflect-101) to a multiple of the grid. As in
  // OpenCV, once either side needs padding both sides grow by `tiles - remainder`, a whole
  // extra tile's worth of pixels on a side the grid already divided.
  cv::Mat padded = grey;
  if (grey.cols % tiles_x != 0 || grey.rows % tiles_y != 0) {
    cv::copyMakeBorder(grey, padded, 0, tiles_y - grey.rows % tiles_y, 0, tiles_x - grey.cols % tiles_x,
                       cv::BORDER_REFLECT_101);
  }
  const int tile_width = padded.cols / tiles_x, tile_height = padded.rows / tiles_y;
  const int tile_pixels = tile_width * tile_height;
  const int clip = clip_limit > 0 ? std::max(static_cast<int>(clip_limit * tile_pixels / kLevels), 1) : 0;

  std::vector<TileLut> luts(static_cast<size_t>(tiles_x) * tiles_y);
  for (int ty = 0; ty < tiles_y; ++ty) {
    for (int tx = 0; tx < tiles_x; ++tx) {
      const cv::Rect tile(tx * tile_width, ty * tile_height, tile_width, tile_height);
      luts[static_cast<size_t>(ty) * tiles_x + tx] = tile_mapping(tile_histogram(padded, tile), clip, tile_pixels);
    }
  }

  // Column geometry: each column blends tile columns left = floor(x/w - 0.5) and left + 1,
  // clamped to the grid. Columns sharing that pair form a run, numbered left + 1 (0 ..
  // tiles_x); `column_run` holds each column's offset into the packed tables.
  const float inverse_width = 1.0f / static_cast<float>(tile_width);
  const int runs = tiles_x + 1;
  std::vector<int> column_run(grey.cols);
  std::vector<float> weight_right(grey.cols);
  for (int x = 0; x < grey.cols; ++x) {
    const float position = static_cast<float>(x) * inverse_width - 0.5f;
    const int left = static_cast<int>(std::floor(position));
    weight_right[x] = position - static_cast<float>(left);
    column_run[x] = (std::clamp(left, -1, tiles_x - 1) + 1) * kLevels;
  }

  std::vector<uint32_t> packed(static_cast<size_t>(runs) * kLevels);
  equalized.create(grey.size(), CV_8UC1);
  const float inverse_height = 1.0f / static_cast<float>(tile_height);
  int packed_band = -2;
  for (int y = 0; y < grey.rows; ++y) {
    const float position = static_cast<float>(y) * inverse_height - 0.5f;
    const int top = static_cast<int>(std::floor(position));
    const float weight_bottom = position - static_cast<float>(top);
    if (top != packed_band) {
      packed_band = top;
      const int top_tile = std::max(top, 0), bottom_tile = std::min(top + 1, tiles_y - 1);
      for (int run = 0; run < runs; ++run) {
        const int left_tile = std::max(run - 1, 0), right_tile = std::min(run, tiles_x - 1);
        const TileLut& top_left = luts[static_cast<size_t>(top_tile) * tiles_x + left_tile];
        const TileLut& top_right = luts[static_cast<size_t>(top_tile) * tiles_x + right_tile];
        const TileLut& bottom_left = luts[static_cast<size_t>(bottom_tile) * tiles_x + left_tile];
        const TileLut& bottom_right = luts[static_cast<size_t>(bottom_tile) * tiles_x + right_tile];
        uint32_t* entries = packed.data() + static_cast<size_t>(run) * kLevels;
        for (int level = 0; level < kLevels; ++level) {
          entries[level] = uint32_t{top_left[level]} | uint32_t{top_right[level]} << 8 |
                           uint32_t{bottom_left[level]} << 16 | uint32_t{bottom_right[level]} << 24;
        }
      }
    }
    blend_row(grey.ptr<uint8_t>(y), equalized.ptr<uint8_t>(y), grey.cols, packed.data(), column_run.data(),
              weight_right.data(), weight_bottom);
  }
}

cv::Mat clahe_equalize(const cv::Mat& grey, double clip_limit, int tiles_x, int tiles_y) {
  cv::Mat equalized;
  clahe_equalize(grey, clip_limit, tiles_x, tiles_y, equalized);
  return equalized;
}

}  // namespace obscura
