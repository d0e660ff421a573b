#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace obscura {

struct ContactSheetTile {
  std::string title;
  cv::Mat image;  // 8-bit grey or BGR, any size
};

// The tiles scaled to `tile_width` (keeping their aspect ratio), each under its title,
// `columns` per row, on white. BGR out.
cv::Mat make_contact_sheet(const std::vector<ContactSheetTile>& tiles, int columns, int tile_width);

constexpr size_t kMethodContactSheetTiles = 16;

struct MethodContactSheet {
  std::string jpeg;  // the sheet as JPEG, under the byte budget
  int jpeg_quality = 0;
  size_t tiles = 0;
  cv::Size size;
};

// `image` through every method (two settings each where they matter), tiled four per
// row and encoded at the largest JPEG quality (90, 85, .., 30) under `byte_budget`;
// throws when even quality 30 does not fit. `progress(done, total)` after each tile.
MethodContactSheet make_method_contact_sheet(const cv::Mat& image, const std::string& name,
                                             const std::filesystem::path& models_dir, uint64_t seed,
                                             size_t byte_budget,
                                             const std::function<void(size_t, size_t)>& progress = {});

}  // namespace obscura
