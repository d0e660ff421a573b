#include "obscura/obfuscation/contact_sheet.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <unistd.h>

#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/batch_obfuscation.h"
#include "obscura/obfuscation/label_directory.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;

cv::Mat make_contact_sheet(const std::vector<ContactSheetTile>& tiles, int columns, int tile_width) {
  if (tiles.empty()) fail("contact sheet: no tiles");
  if (columns < 1 || tile_width < 32) fail("contact sheet: need columns >= 1 and tile_width >= 32");
  constexpr int kGap = 6;
  constexpr int kTitleHeight = 22;
  int tile_height = 0;
  for (const ContactSheetTile& tile : tiles) {
    if (tile.image.empty()) fail("contact sheet: tile '{}' is empty", tile.title);
    tile_height = std::max(tile_height, static_cast<int>(std::lround(tile.image.rows * double(tile_width) / tile.image.cols)));
  }
  const int rows = (static_cast<int>(tiles.size()) + columns - 1) / columns;
  const int cell_width = tile_width + kGap;
  const int cell_height = tile_height + kTitleHeight + kGap;
  cv::Mat sheet(rows * cell_height + kGap, columns * cell_width + kGap, CV_8UC3, cv::Scalar(255, 255, 255));
  for (size_t i = 0; i < tiles.size(); ++i) {
    const int x = kGap + static_cast<int>(i % columns) * cell_width;
    const int y = kGap + static_cast<int>(i / columns) * cell_height;
    cv::Mat bgr = tiles[i].image;
    if (bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
    const int height = static_cast<int>(std::lround(bgr.rows * double(tile_width) / bgr.cols));
    cv::Mat scaled;
    cv::resize(bgr, scaled, cv::Size(tile_width, height), 0, 0, cv::INTER_AREA);
    scaled.copyTo(sheet(cv::Rect(x, y + kTitleHeight, tile_width, height)));
    cv::rectangle(sheet, cv::Rect(x - 1, y + kTitleHeight - 1, tile_width + 2, height + 2), cv::Scalar(160, 160, 160));
    cv::putText(sheet, tiles[i].title, cv::Point(x + 2, y + kTitleHeight - 6), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  return sheet;
}

MethodContactSheet make_method_contact_sheet(const cv::Mat& image, const std::string& name,
                                             const fs::path& models_dir, uint64_t seed, size_t byte_budget,
                                             const std::function<void(size_t, size_t)>& progress) {
  // The labels method renders label maps made elsewhere; the sheet feeds it the fine
  // segmentation, written to a temporary folder.
  const fs::path label_dir = fs::temp_directory_path() / fmt::format("obscura_contact_sheet_{}", ::getpid());
  fs::create_directories(label_dir);
  const std::string dir = label_dir.string();
  const std::array<std::pair<std::string, std::string>, kMethodContactSheetTiles> entries = {{
      {"original", "original"},
      {"blur ksize=41", "blur(ksize=41)"},
      {"blur ksize=81", "blur(ksize=81)"},
      {"pixelize factor=10", "pixelize(factor=10)"},
      {"pixelize factor=20", "pixelize(factor=20)"},
      {"canny", "canny"},
      {"edges-ldc", "edges-ldc"},
      {"segment coarse masks", "segment(granularity=coarse,render=masks)"},
      {"segment coarse borders", "segment(granularity=coarse,render=borders)"},
      {"segment fine masks", "segment(granularity=fine,render=masks)"},
      {"segment fine borders", "segment(granularity=fine,render=borders)"},
      {"segment fine borders text-filter", "segment(granularity=fine,render=borders,text-filter=1)"},
      {"labels semantic (fine map)", "labels(dir=" + dir + ",render=semantic)"},
      {"labels random (fine map)", "labels(dir=" + dir + ",render=random)"},
      {"anonymize single box", "anonymize(fill=single,shape=box)"},
      {"anonymize inpaint refined", "anonymize(fill=inpaint,shape=refined)"},
  }};
  std::vector<ContactSheetTile> tiles;
  try {
    for (const auto& [title, scheme] : entries) {
      const auto obfuscator = make_obfuscator(ObfuscationScheme::parse(scheme), models_dir);
      const ObfuscatedImage result = obfuscator->apply(image, {models_dir, seed, name});
      if (scheme == "segment(granularity=fine,render=masks)") {
        write_label_png(obfuscated_output_path(label_dir, name, ImageFormat::png), result.labels);
      }
      tiles.push_back({title, result.image});
      if (progress) progress(tiles.size(), entries.size());
    }
  } catch (...) {
    fs::remove_all(label_dir);
    throw;
  }
  fs::remove_all(label_dir);

  MethodContactSheet sheet;
  const cv::Mat pixels = make_contact_sheet(tiles, 4, 400);
  sheet.tiles = tiles.size();
  sheet.size = pixels.size();
  for (sheet.jpeg_quality = 90; sheet.jpeg_quality >= 30; sheet.jpeg_quality -= 5) {
    EncodeOptions encode;
    encode.jpeg_quality = sheet.jpeg_quality;
    sheet.jpeg = encode_image(pixels, ImageFormat::jpg, encode);
    if (sheet.jpeg.size() < byte_budget) return sheet;
  }
  fail("contact sheet does not fit in {} bytes even at JPEG quality 30", byte_budget);
}

}  // namespace obscura
