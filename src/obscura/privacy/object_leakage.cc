#include "obscura/privacy/object_leakage.h"

#include <algorithm>
#include <tuple>

#include <opencv2/imgproc.hpp>

#include "obscura/util/error.h"

namespace obscura {

const std::vector<std::string>& privacy_categories() {
  static const std::vector<std::string> categories = {"person", "vehicle", "screen", "face"};
  return categories;
}

std::string privacy_category(const std::string& label) {
  static const std::map<std::string, std::string> categories = {
      {"person", "person"},  {"bicycle", "vehicle"}, {"car", "vehicle"},    {"motorcycle", "vehicle"},
      {"bus", "vehicle"},    {"truck", "vehicle"},   {"tv", "screen"},      {"laptop", "screen"},
      {"cell_phone", "screen"}, {"face", "face"}};
  const auto it = categories.find(label);
  return it == categories.end() ? "" : it->second;
}

PrivateObjectDetector::PrivateObjectDetector(const std::filesystem::path& models_dir)
    : objects_(models_dir), faces_(models_dir) {}

std::vector<Detection> PrivateObjectDetector::detect(const cv::Mat& image) const {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    fail("object detection: expected an 8-bit grey or BGR image");
  }
  cv::Mat bgr = image;
  if (image.channels() == 1) cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  std::vector<Detection> found = objects_.detect(bgr);
  const std::vector<Detection> faces = faces_.detect(bgr);
  found.insert(found.end(), faces.begin(), faces.end());
  std::vector<Detection> kept;
  for (Detection& detection : found) {
    const std::string category = privacy_category(detection.label);
    if (category.empty()) continue;
    detection.label = category;
    kept.push_back(std::move(detection));
  }
  return kept;
}

CategoryLeakage& CategoryLeakage::operator+=(const CategoryLeakage& other) {
  original += other.original;
  recalled += other.recalled;
  obfuscated += other.obfuscated;
  return *this;
}

namespace {

double iou(const cv::Rect2f& a, const cv::Rect2f& b) {
  const double intersection = (a & b).area();
  const double united = a.area() + b.area() - intersection;
  return united > 0 ? intersection / united : 0.0;
}

}  // namespace

ObjectLeakage measure_object_leakage(const std::vector<Detection>& original,
                                     const std::vector<Detection>& obfuscated, double min_iou) {
  if (!(min_iou > 0 && min_iou <= 1)) fail("object leakage: min_iou {} must be in (0, 1]", min_iou);
  ObjectLeakage leakage;
  for (const std::string& category : privacy_categories()) leakage[category];
  for (const Detection& d : original) ++leakage[d.label].original;
  for (const Detection& d : obfuscated) ++leakage[d.label].obfuscated;
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t i = 0; i < original.size(); ++i) {
    for (size_t j = 0; j < obfuscated.size(); ++j) {
      if (original[i].label != obfuscated[j].label) continue;
      const double overlap = iou(original[i].box, obfuscated[j].box);
      if (overlap >= min_iou) pairs.emplace_back(overlap, i, j);
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) { return std::get<0>(a) > std::get<0>(b); });
  std::vector<bool> original_used(original.size(), false), obfuscated_used(obfuscated.size(), false);
  for (const auto& [overlap, i, j] : pairs) {
    if (original_used[i] || obfuscated_used[j]) continue;
    original_used[i] = obfuscated_used[j] = true;
    ++leakage[original[i].label].recalled;
  }
  return leakage;
}

}  // namespace obscura
