#include "obscura/features/features.h"

#include <algorithm>
#include <cmath>

#include "obscura/util/error.h"

namespace obscura {

const char* descriptor_kind_name(DescriptorKind kind) {
  switch (kind) {
    case DescriptorKind::kFloat: return "float";
    case DescriptorKind::kUint8: return "uint8";
    case DescriptorKind::kBinary: return "binary";
  }
  return "?";
}

int descriptor_cv_type(DescriptorKind kind) { return kind == DescriptorKind::kFloat ? CV_32F : CV_8U; }

cv::Mat to_whole_bytes(const cv::Mat& descriptors, const std::string& context) {
  CV_Assert(descriptors.type() == CV_32F);
  cv::Mat bytes(descriptors.rows, descriptors.cols, CV_8U);
  for (int r = 0; r < descriptors.rows; ++r) {
    const float* in = descriptors.ptr<float>(r);
    uint8_t* out = bytes.ptr<uint8_t>(r);
    for (int c = 0; c < descriptors.cols; ++c) {
      if (!(in[c] >= 0 && in[c] <= 255 && in[c] == std::floor(in[c]))) {
        fail("{}: descriptor {} holds {} at {}, expected a whole number in 0..255", context, r, in[c], c);
      }
      out[c] = static_cast<uint8_t>(in[c]);
    }
  }
  return bytes;
}

void Features::check(const std::string& context) const {
  if (!descriptors.empty()) {
    if (descriptors.type() != descriptor_cv_type(descriptor_kind)) {
      fail("{}: {} descriptors must be {}, got OpenCV type {}", context, descriptor_kind_name(descriptor_kind),
           descriptor_kind == DescriptorKind::kFloat ? "CV_32F" : "CV_8U", descriptors.type());
    }
    if (static_cast<size_t>(descriptors.rows) != keypoints.size()) {
      fail("{}: {} keypoints but {} descriptor rows", context, keypoints.size(),
           descriptors.rows);
    }
  }
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const Keypoint& kp = keypoints[i];
    if (!std::isfinite(kp.x) || !std::isfinite(kp.y) || !std::isfinite(kp.scale) ||
        !std::isfinite(kp.orientation) || !std::isfinite(kp.score)) {
      fail("{}: keypoint {} is not finite", context, i);
    }
  }
}

void check_matches(const std::vector<Match>& matches, size_t query_size,
                   size_t reference_size, const std::string& context) {
  for (size_t i = 0; i < matches.size(); ++i) {
    const Match& m = matches[i];
    if (m.query < 0 || static_cast<size_t>(m.query) >= query_size) {
      fail("{}: match {} refers to query keypoint {}, expected 0..{}", context, i, m.query,
           static_cast<long>(query_size) - 1);
    }
    if (m.reference < 0 || static_cast<size_t>(m.reference) >= reference_size) {
      fail("{}: match {} refers to reference keypoint {}, expected 0..{}", context, i,
           m.reference, static_cast<long>(reference_size) - 1);
    }
  }
}

std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> matched_pixels(const Features& query,
                                                                        const Features& reference,
                                                                        const std::vector<Match>& matches) {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pixels;
  pixels.reserve(matches.size());
  for (const Match& match : matches) {
    pixels.emplace_back(query.keypoints[match.query].position(), reference.keypoints[match.reference].position());
  }
  return pixels;
}

void keep_most_confident(std::vector<Match>& matches, int n) {
  std::stable_sort(matches.begin(), matches.end(),
                   [](const Match& a, const Match& b) { return a.confidence > b.confidence; });
  if (n > 0 && matches.size() > static_cast<size_t>(n)) matches.resize(n);
}

}  // namespace obscura
