#pragma once

#include <string>

#include "obscura/features/extraction_options.h"
#include "obscura/features/extractor.h"

namespace obscura {

// The classical detectors and descriptors OpenCV provides.
enum class OpenCVFeature {
  kSift,      // 128-D float
  kRootSift,  // SIFT, L1-normalised and square-rooted (Arandjelović & Zisserman 2012)
  kAkaze,     // 61-byte binary (MLDB)
  kOrb,       // 32-byte binary
};

struct OpenCVExtractorOptions {
  ExtractionOptions common;
  // SIFT / RootSIFT: DoG contrast threshold (OpenCV's default 0.04 / 3 per octave layer).
  double sift_contrast_threshold = 0.04;
  // AKAZE: detector response threshold.
  double akaze_threshold = 0.001;
  // ORB: FAST threshold.
  int orb_fast_threshold = 20;

  static OpenCVExtractorOptions from_params(OpenCVFeature feature, const Params& params);
  void check() const;
};

class OpenCVExtractor final : public FeatureExtractor {
 public:
  OpenCVExtractor(OpenCVFeature feature, OpenCVExtractorOptions options);

  Features extract(const cv::Mat& image) const override;
  std::string name() const override;
  std::string signature() const override;

 private:
  OpenCVFeature feature_;
  OpenCVExtractorOptions options_;
};

// RootSIFT from SIFT features of the same image and options (the same keypoints, each
// descriptor root-normalized): exactly what the RootSIFT extractor gives, without a second
// extraction. Throws when `sift` holds other features.
Features root_sift_from_sift(const Features& sift);

// Whether `root_sift` is the RootSIFT extractor with the options of SIFT extractor `sift`,
// so that root_sift_from_sift of the latter's features equals the former's.
bool is_root_sift_of(const FeatureExtractor& root_sift, const FeatureExtractor& sift);

}  // namespace obscura
