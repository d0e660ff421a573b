#include "obscura/obfuscation/label_directory.h"

#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;

LabelDirectory::LabelDirectory(fs::path dir) : dir_(std::move(dir)) {
  if (dir_.empty()) fail("labels: no label folder given (set dir=LABEL_DIR)");
  if (!fs::is_directory(dir_)) fail("labels: label folder {} does not exist", dir_.string());
}

cv::Mat LabelDirectory::load(const std::string& image_name, cv::Size size) const {
  if (image_name.empty()) fail("labels: the image has no name to look its label map up by");
  const fs::path relative(image_name);
  std::vector<fs::path> candidates;
  for (const char* extension : {".png", ".tif", ".tiff"}) {
    fs::path candidate = relative;
    candidates.push_back(candidate.replace_extension(extension));
  }
  candidates.push_back(fs::path(image_name + ".png"));
  fs::path found;
  for (const fs::path& candidate : candidates) {
    if (fs::is_regular_file(dir_ / candidate)) {
      found = dir_ / candidate;
      break;
    }
  }
  if (found.empty()) {
    std::string tried;
    for (const fs::path& candidate : candidates) tried += (tried.empty() ? "" : ", ") + candidate.string();
    fail("labels: no label map for {} in {} (looked for {})", image_name, dir_.string(), tried);
  }
  DecodeOptions options;
  options.keep_16bit = true;
  cv::Mat labels = read_image(found, options);
  if (labels.channels() != 1 || (labels.depth() != CV_8U && labels.depth() != CV_16U)) {
    fail("labels: {} is not a one-channel 8 or 16-bit label map", found.string());
  }
  if (labels.size() != size) {
    const double aspect_labels = static_cast<double>(labels.cols) / labels.rows;
    const double aspect_image = static_cast<double>(size.width) / size.height;
    if (std::abs(aspect_labels / aspect_image - 1.0) > 0.01) {
      fail("labels: {} is {}x{}, the image {}x{} (a label map must have the image's size or aspect ratio)",
           found.string(), labels.cols, labels.rows, size.width, size.height);
    }
    cv::resize(labels, labels, size, 0, 0, cv::INTER_NEAREST_EXACT);
  }
  return labels;
}

void write_label_png(const fs::path& path, const cv::Mat& labels) {
  double max_label = 0;
  cv::minMaxLoc(labels, nullptr, &max_label);
  if (max_label > 65535) fail("{}: more than 65536 segments: cannot store them as a 16-bit PNG", path.string());
  cv::Mat labels16;
  labels.convertTo(labels16, CV_16U);
  fs::create_directories(path.parent_path());
  write_image(path, labels16, ImageFormat::png);
}

}  // namespace obscura
