#include "obscura/features/imported_features.h"

#include <fmt/format.h>

#include "obscura/features/hloc_h5.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

std::string descriptor_kind(const Features& features) {
  return fmt::format("{}x{}", features.descriptors.cols, features.binary() ? "uint8" : "float32");
}

}  // namespace

ImportedFeatures::ImportedFeatures(const std::filesystem::path& file) : file_(file) {
  const std::vector<std::string> names = list_hloc_features(file);
  if (names.empty()) fail("{}: no image group holds 'keypoints' (not an hloc features file)", file.string());
  names_.insert(names.begin(), names.end());
  const Features first = read_hloc_features(file, names.front());
  if (first.descriptors.cols == 0) fail("{}:/{}: missing dataset 'descriptors'", file.string(), names.front());
  signature_ = fmt::format("hloc:{}:{}", file.stem().string(), descriptor_kind(first));
}

Features ImportedFeatures::of(const std::string& image_name, std::optional<cv::Size> expected_size) const {
  if (!has(image_name)) fail("{}: no features for image {}", file_.string(), image_name);
  Features features = read_hloc_features(file_, image_name, signature_);
  const std::string where = file_.string() + ":/" + image_name;
  if (features.descriptors.cols == 0) fail("{}: missing dataset 'descriptors'", where);
  if (signature_ != fmt::format("hloc:{}:{}", file_.stem().string(), descriptor_kind(features))) {
    fail("{}: descriptors are {}, the file's first image has {}", where, descriptor_kind(features), signature_);
  }
  if (expected_size && features.image_size.area() > 0 && features.image_size != *expected_size) {
    fail("{}/image_size: {}x{}, but the image is {}x{} (keypoints must be in the image's own pixels)", where,
         features.image_size.width, features.image_size.height, expected_size->width, expected_size->height);
  }
  if (expected_size && features.image_size.area() == 0) features.image_size = *expected_size;
  return features;
}

}  // namespace obscura
