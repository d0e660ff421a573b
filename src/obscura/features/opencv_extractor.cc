#include "obscura/features/opencv_extractor.h"

#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <opencv2/features2d.hpp>

#include "obscura/features/binary_rendering.h"
#include "obscura/features/image_resizing.h"
#include "obscura/features/keypoint_selection.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

constexpr float kOrbScaleFactor = 1.2f;

const char* feature_name(OpenCVFeature feature) {
  switch (feature) {
    case OpenCVFeature::kSift: return "sift";
    case OpenCVFeature::kRootSift: return "rootsift";
    case OpenCVFeature::kAkaze: return "akaze";
    case OpenCVFeature::kOrb: return "orb";
  }
  return "?";
}

// Rows become sqrt(d / |d|_1): the Hellinger kernel on SIFT histograms, compared with
// plain Euclidean distance (and unit L2 norm as a side effect).
void root_normalize(cv::Mat& descriptors) {
  for (int r = 0; r < descriptors.rows; ++r) {
    float* row = descriptors.ptr<float>(r);
    double l1 = 0;
    for (int c = 0; c < descriptors.cols; ++c) l1 += std::abs(row[c]);
    const double inv = l1 > 0 ? 1.0 / l1 : 0.0;
    for (int c = 0; c < descriptors.cols; ++c) {
      row[c] = static_cast<float>(std::sqrt(std::abs(row[c]) * inv));
    }
  }
}

// What to add to an OpenCV keypoint position to get COLMAP's convention. Nominally 0.5,
// but OpenCV scales some positions without aligning pixel centres (measured by matching
// an image against its exact half-size copy, where x_half = x_full / 2 must hold):
// - SIFT doubles the image first (centre-aligned resize) and then halves the positions,
//   which puts every keypoint 0.25 px too far right and down;
// - ORB multiplies level-l positions by the level's scale s = 1.2^l, where
//   centre-aligned pyramids need x·s + (s − 1)/2.
float pixel_centre_offset(OpenCVFeature feature, const cv::KeyPoint& kp) {
  switch (feature) {
    case OpenCVFeature::kSift:
    case OpenCVFeature::kRootSift:
      return 0.25f;
    case OpenCVFeature::kOrb:
      return 0.5f * std::pow(kOrbScaleFactor, static_cast<float>(std::max(0, kp.octave)));
    case OpenCVFeature::kAkaze:
      return 0.5f;
  }
  return 0.5f;
}

}  // namespace

OpenCVExtractorOptions OpenCVExtractorOptions::from_params(OpenCVFeature feature,
                                                           const Params& params) {
  OpenCVExtractorOptions options;
  ExtractionOptions defaults;
  if (feature == OpenCVFeature::kOrb || feature == OpenCVFeature::kAkaze) {
    defaults.max_keypoints = 8192;
  }
  options.common = ExtractionOptions::from_params(params, defaults);
  if (feature == OpenCVFeature::kSift || feature == OpenCVFeature::kRootSift) {
    options.sift_contrast_threshold =
        params.get_double("contrast_threshold", options.sift_contrast_threshold);
  } else if (feature == OpenCVFeature::kAkaze) {
    options.akaze_threshold = params.get_double("threshold", options.akaze_threshold);
  } else {
    options.orb_fast_threshold = params.get_int("fast_threshold", options.orb_fast_threshold);
  }
  options.check();
  return options;
}

void OpenCVExtractorOptions::check() const {
  common.check();
  if (!(sift_contrast_threshold > 0)) {
    fail("contrast_threshold must be > 0, got {}", sift_contrast_threshold);
  }
  if (!(akaze_threshold > 0)) fail("threshold must be > 0, got {}", akaze_threshold);
  if (orb_fast_threshold < 1 || orb_fast_threshold > 255) {
    fail("fast_threshold must be in 1..255, got {}", orb_fast_threshold);
  }
}

OpenCVExtractor::OpenCVExtractor(OpenCVFeature feature, OpenCVExtractorOptions options)
    : feature_(feature), options_(std::move(options)) {
  options_.check();
}

std::string OpenCVExtractor::name() const { return feature_name(feature_); }

std::string OpenCVExtractor::signature() const {
  std::string own;
  switch (feature_) {
    case OpenCVFeature::kSift:
    case OpenCVFeature::kRootSift:
      own = fmt::format(",contrast_threshold={}", options_.sift_contrast_threshold);
      break;
    case OpenCVFeature::kAkaze:
      own = fmt::format(",threshold={}", options_.akaze_threshold);
      break;
    case OpenCVFeature::kOrb:
      own = fmt::format(",fast_threshold={}", options_.orb_fast_threshold);
      break;
  }
  return fmt::format("{}:{}{}", name(), options_.common.to_string(), own);
}

Features OpenCVExtractor::extract(const cv::Mat& image) const {
  const cv::Mat gray = render_for_extraction(to_gray_8u(image, feature_name(feature_)), options_.common.rendering);
  const ResizedImage resized = resize_to_max_size(gray, options_.common.max_size);
  const ExtractionOptions& common = options_.common;

  // A fresh detector per call: cv::Feature2D objects keep per-call state and are not
  // safe to share between threads.
  cv::Ptr<cv::Feature2D> detector;
  switch (feature_) {
    case OpenCVFeature::kSift:
    case OpenCVFeature::kRootSift:
      detector = cv::SIFT::create(0, 3, options_.sift_contrast_threshold);
      break;
    case OpenCVFeature::kAkaze:
      detector = cv::AKAZE::create(cv::AKAZE::DESCRIPTOR_MLDB, 0, 3,
                                   static_cast<float>(options_.akaze_threshold));
      break;
    case OpenCVFeature::kOrb: {
      // ORB keeps its n best itself; ask for more when spreading them afterwards.
      const int wanted = common.max_keypoints > 0 ? common.max_keypoints : 100000;
      detector = cv::ORB::create(common.even_distribution ? 4 * wanted : wanted, kOrbScaleFactor, 8, 31,
                                 0, 2, cv::ORB::HARRIS_SCORE, 31,
                                 options_.orb_fast_threshold);
      break;
    }
  }
  std::vector<cv::KeyPoint> cv_keypoints;
  cv::Mat descriptors;
  detector->detectAndCompute(resized.image, cv::noArray(), cv_keypoints, descriptors);

  Features features;
  features.extractor = name();
  features.image_size = image.size();
  features.keypoints.reserve(cv_keypoints.size());
  for (const cv::KeyPoint& kp : cv_keypoints) {
    Keypoint keypoint;
    const float offset = pixel_centre_offset(feature_, kp);
    keypoint.x = kp.pt.x + offset;
    keypoint.y = kp.pt.y + offset;
    keypoint.scale = kp.size;
    keypoint.orientation =
        kp.angle >= 0 ? static_cast<float>(kp.angle * std::numbers::pi / 180.0) : 0.0f;
    keypoint.score = kp.response;
    features.keypoints.push_back(keypoint);
  }
  if (descriptors.empty()) {
    descriptors.create(0, feature_ == OpenCVFeature::kAkaze ? 61
                          : feature_ == OpenCVFeature::kOrb ? 32 : 128,
                       feature_ == OpenCVFeature::kSift || feature_ == OpenCVFeature::kRootSift
                           ? CV_32F : CV_8U);
  }
  features.descriptors = descriptors;
  switch (feature_) {
    case OpenCVFeature::kSift:
      // OpenCV rounds SIFT to bytes even in float output: a quarter of the memory, and
      // integer dot products, with the same distances.
      features.descriptors = to_whole_bytes(descriptors, "SIFT descriptors");
      features.descriptor_kind = DescriptorKind::kUint8;
      break;
    case OpenCVFeature::kRootSift:
      root_normalize(features.descriptors);
      break;
    case OpenCVFeature::kAkaze:
    case OpenCVFeature::kOrb:
      features.descriptor_kind = DescriptorKind::kBinary;
      break;
  }

  keep_features(features, select_keypoints(features.keypoints, common.max_keypoints,
                                           common.even_distribution, common.distribution_cells,
                                           resized.image.size()));
  resized.to_original(features.keypoints);
  return features;
}

Features root_sift_from_sift(const Features& sift) {
  if (sift.extractor != feature_name(OpenCVFeature::kSift)) {
    fail("RootSIFT from SIFT: got {} features", sift.extractor.empty() ? "unnamed" : sift.extractor);
  }
  Features root = sift;
  root.extractor = feature_name(OpenCVFeature::kRootSift);
  // SIFT is kept as whole bytes; RootSIFT is computed from the same whole numbers in float.
  sift.descriptors.convertTo(root.descriptors, CV_32F);
  root.descriptor_kind = DescriptorKind::kFloat;
  root_normalize(root.descriptors);
  return root;
}

bool is_root_sift_of(const FeatureExtractor& root_sift, const FeatureExtractor& sift) {
  const std::string sift_name = feature_name(OpenCVFeature::kSift);
  const std::string root_name = feature_name(OpenCVFeature::kRootSift);
  return sift.name() == sift_name && root_sift.name() == root_name &&
         root_sift.signature().substr(root_name.size()) == sift.signature().substr(sift_name.size());
}

}  // namespace obscura
