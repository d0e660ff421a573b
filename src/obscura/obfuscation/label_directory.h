#pragma once

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace obscura {

// Label maps made elsewhere (SAM / SAM2 automatic masks, Mask2Former, ...): one integer
// label per pixel, 8 or 16-bit PNG or TIFF, one file per image. The map of image
// "sub/name.jpg" is DIR/sub/name.png (or .tif, .tiff, or DIR/sub/name.jpg.png).
class LabelDirectory {
 public:
  // Throws when `dir` is not a folder.
  explicit LabelDirectory(std::filesystem::path dir);

  // The label map for `image_name` (CV_8UC1 or CV_16UC1) at `size`. A map of another
  // size with the same aspect ratio (within 1%) is resized with nearest neighbour;
  // otherwise, and when no file matches, this throws naming what was looked for.
  cv::Mat load(const std::string& image_name, cv::Size size) const;

  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

// Writes segment ids (CV_32S, as ObfuscatedImage::labels) as the 16-bit PNG a
// LabelDirectory reads, creating the parent folder; throws when there are more than
// 65536 segments.
void write_label_png(const std::filesystem::path& path, const cv::Mat& labels);

}  // namespace obscura
