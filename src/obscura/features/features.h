#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace obscura {

// A detected point. Positions use COLMAP's pixel convention: the centre of the top-left
// pixel is (0.5, 0.5), so an OpenCV keypoint (u, v) becomes (u + 0.5, v + 0.5).
struct Keypoint {
  float x = 0;
  float y = 0;
  float scale = 0;        // diameter of the described neighbourhood in pixels (0: none)
  float orientation = 0;  // radians, measured as OpenCV measures angles (0: none)
  float score = 0;        // detector response; higher = stronger

  bool operator==(const Keypoint& other) const = default;
  Eigen::Vector2d position() const { return {x, y}; }
};

// What descriptor rows hold, so how they are stored and compared. Two kinds share CV_8U,
// so the kind is stated, never guessed from the OpenCV type.
enum class DescriptorKind {
  kFloat,  // CV_32F values, Euclidean distance (XFeat, RootSIFT, imported hloc descriptors)
  kUint8,  // CV_8U whole numbers 0..255, Euclidean distance (OpenCV's SIFT, kept losslessly)
  kBinary, // CV_8U bit strings, Hamming distance (ORB, AKAZE)
};
const char* descriptor_kind_name(DescriptorKind kind);  // "float", "uint8", "binary"
int descriptor_cv_type(DescriptorKind kind);            // CV_32F or CV_8U

// The local features of one image.
struct Features {
  std::vector<Keypoint> keypoints;
  cv::Mat descriptors;     // N×D of descriptor_cv_type(descriptor_kind)
  DescriptorKind descriptor_kind = DescriptorKind::kFloat;
  std::string extractor;   // which extractor made them ("sift", "xfeat", "hloc", ...)
  cv::Size image_size;     // size of the image the keypoints refer to (0×0: unknown)

  size_t size() const { return keypoints.size(); }
  bool binary() const { return descriptor_kind == DescriptorKind::kBinary; }

  // Throws naming `context` when the keypoints and descriptors disagree (row count,
  // OpenCV type against descriptor_kind) or a keypoint is not finite.
  void check(const std::string& context) const;
};

// `descriptors` (CV_32F) as CV_8U, for descriptors that hold whole numbers 0..255 (OpenCV's
// SIFT). Throws naming `context` when a value is not one, so the conversion is lossless.
cv::Mat to_whole_bytes(const cv::Mat& descriptors, const std::string& context);

// A correspondence between keypoint `query` of one image and `reference` of another.
struct Match {
  int query = 0;
  int reference = 0;
  float confidence = 0;  // higher = better; comparable within one matcher's output

  bool operator==(const Match& other) const = default;
};

// Throws naming `context` when a match index is outside [0, query_size) / [0,
// reference_size).
void check_matches(const std::vector<Match>& matches, size_t query_size,
                   size_t reference_size, const std::string& context);

// Each match as the pixel positions of its two keypoints (query, reference), in order.
std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> matched_pixels(const Features& query,
                                                                        const Features& reference,
                                                                        const std::vector<Match>& matches);

// Keeps the `n` most confident matches (all when n <= 0 or fewer), most confident first;
// ties keep their input order so the result is deterministic.
void keep_most_confident(std::vector<Match>& matches, int n);

}  // namespace obscura
