// Feature blobs (format 2): exact round trips of every descriptor kind, half precision
// for float descriptors, and errors for damaged, foreign or format 1 blobs.

#include "obscura/features/feature_cache.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

void expect_error(const std::function<void()>& call, const std::string& part) {
  const std::string message = testing::error_of(call);
  EXPECT_NE(message.find(part), std::string::npos) << message;
}

// `n` keypoints with random descriptors of `kind` (128 values; 32 bytes for binary).
Features random_features(int n, DescriptorKind kind, uint64_t seed) {
  Random rng(seed);
  Features f;
  f.descriptor_kind = kind;
  f.descriptors.create(n, kind == DescriptorKind::kBinary ? 32 : 128, descriptor_cv_type(kind));
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < f.descriptors.cols; ++d) {
      if (kind == DescriptorKind::kFloat) f.descriptors.at<float>(i, d) = static_cast<float>(rng.normal());
      else f.descriptors.at<uint8_t>(i, d) = static_cast<uint8_t>(rng.uniform_index(256));
    }
    f.keypoints.push_back({static_cast<float>(i), 0, 1, 0, 1});
  }
  return f;
}

TEST(FeatureCache, RoundTripsExactlyAndRejectsDamage) {
  Features f = random_features(20, DescriptorKind::kFloat, 3);
  f.extractor = "sift";
  f.image_size = cv::Size(640, 480);
  f.keypoints[3] = {1.25f, 2.5f, 3.0f, 0.5f, 0.125f};
  const std::string blob = serialize_features(f, "sift:v1");
  const Features back = deserialize_features(blob, "cache", "sift:v1");
  EXPECT_EQ(back.keypoints, f.keypoints);
  EXPECT_EQ(back.extractor, "sift");
  EXPECT_EQ(back.image_size, f.image_size);
  EXPECT_EQ(cv::norm(back.descriptors, f.descriptors, cv::NORM_INF), 0);
  EXPECT_EQ(features_signature(blob, "cache"), "sift:v1");
  EXPECT_EQ(back.descriptor_kind, DescriptorKind::kFloat);

  const Features binary = random_features(5, DescriptorKind::kBinary, 4);
  const Features binary_back = deserialize_features(serialize_features(binary, "orb"), "cache");
  EXPECT_EQ(binary_back.descriptors.type(), CV_8U);
  EXPECT_EQ(binary_back.descriptor_kind, DescriptorKind::kBinary);
  EXPECT_EQ(cv::norm(binary_back.descriptors, binary.descriptors, cv::NORM_INF), 0);

  const Features bytes = random_features(20, DescriptorKind::kUint8, 5);
  const std::string byte_blob = serialize_features(bytes, "sift");
  const Features bytes_back = deserialize_features(byte_blob, "cache");
  EXPECT_EQ(bytes_back.descriptor_kind, DescriptorKind::kUint8);
  EXPECT_EQ(cv::norm(bytes_back.descriptors, bytes.descriptors, cv::NORM_INF), 0);
  // One byte per value where float32 copies of the same numbers take four.
  Features as_float = bytes;
  bytes.descriptors.convertTo(as_float.descriptors, CV_32F);
  as_float.descriptor_kind = DescriptorKind::kFloat;
  EXPECT_EQ(serialize_features(as_float, "sift").size() - byte_blob.size(), bytes.descriptors.total() * 3);
  Features empty;
  empty.descriptors.create(0, 64, CV_32F);
  EXPECT_EQ(deserialize_features(serialize_features(empty, "x"), "cache").descriptors.cols, 64);

  std::string corrupted = blob;
  corrupted[corrupted.size() / 2] ^= 0x10;
  expect_error([&] { deserialize_features(corrupted, "map.db:features/3"); }, "map.db:features/3: checksum mismatch");
  expect_error([&] { deserialize_features(blob.substr(0, blob.size() - 7), "c"); }, "truncated");
  expect_error([&] { deserialize_features(blob.substr(0, 20), "c"); }, "not an Obscura data blob");
  expect_error([&] { deserialize_features(blob, "c", "sift:v2"); }, "computed by 'sift:v1'");
  std::string other_version = blob;
  other_version[12] = 9;
  expect_error([&] { deserialize_features(other_version, "c"); }, "format version 9");
  other_version[12] = 1;  // float32 SIFT from before byte descriptors
  expect_error([&] { deserialize_features(other_version, "c"); }, "rebuild the map with `obscura map build`");
}

TEST(FeatureCache, HalfPrecisionRoundsFloatDescriptorsOnly) {
  const Features f = random_features(50, DescriptorKind::kFloat, 6);
  const std::string full = serialize_features(f, "xfeat");
  const std::string half = serialize_features(f, "xfeat", FloatStorage::kFloat16);
  EXPECT_EQ(full.size() - half.size(), f.descriptors.total() * 2);
  const Features back = deserialize_features(half, "cache");
  ASSERT_EQ(back.descriptors.type(), CV_32F);
  double worst = 0;
  for (int r = 0; r < f.descriptors.rows; ++r) {
    for (int c = 0; c < f.descriptors.cols; ++c) {
      const float value = f.descriptors.at<float>(r, c);
      worst = std::max(worst, double{std::abs(back.descriptors.at<float>(r, c) - value) / std::max(std::abs(value), 1e-3f)});
    }
  }
  EXPECT_GT(worst, 0);          // rounded...
  EXPECT_LE(worst, 1.0 / 1024);  // ...to half precision's 11 significant bits
  Features huge = f;
  huge.descriptors.at<float>(0, 0) = 1e6f;
  expect_error([&] { serialize_features(huge, "x", FloatStorage::kFloat16); }, "half precision's range");
}

}  // namespace
}  // namespace obscura
