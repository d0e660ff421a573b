#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "obscura/detection/detection.h"
#include "obscura/detection/face_detector.h"
#include "obscura/detection/object_detector.h"

namespace obscura {

// The private object kinds measured: "person", "vehicle" (bicycle, car, motorcycle, bus,
// truck), "screen" (tv, laptop, cell_phone) from NanoDet-m, and "face" from YuNet.
const std::vector<std::string>& privacy_categories();
// The category of a detection's label, or "" when it is none of them.
std::string privacy_category(const std::string& label);

// NanoDet-m and YuNet, keeping only detections of the privacy categories. Each returned
// detection's label is its category. detect() is thread-safe.
class PrivateObjectDetector {
 public:
  explicit PrivateObjectDetector(const std::filesystem::path& models_dir);
  // 8-bit grey or BGR.
  std::vector<Detection> detect(const cv::Mat& image) const;

 private:
  ObjectDetector objects_;
  FaceDetector faces_;
};

struct CategoryLeakage {
  int original = 0;    // detections in the original
  int recalled = 0;    // of those, found again in the obfuscated image
  int obfuscated = 0;  // detections in the obfuscated image, matched or not
  double recall() const { return original ? static_cast<double>(recalled) / original : 0.0; }
  CategoryLeakage& operator+=(const CategoryLeakage& other);
};

// Per category (every one of privacy_categories(), present or not).
using ObjectLeakage = std::map<std::string, CategoryLeakage>;

// An original detection is recalled when an obfuscated-image detection of the same
// category overlaps it with IoU >= `min_iou`; matching is one-to-one, highest IoU first.
ObjectLeakage measure_object_leakage(const std::vector<Detection>& original,
                                     const std::vector<Detection>& obfuscated, double min_iou = 0.5);

}  // namespace obscura
