#include "obscura/sfm/image_pairs.h"

#include <random>

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

TEST(ImagePairs, AllPairsOnceEach) {
  EXPECT_EQ(all_image_pairs(4), (std::vector<std::pair<int, int>>{{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}}));
  EXPECT_TRUE(all_image_pairs(1).empty());
  ImagePairOptions options;
  options.exhaustive_max_images = 1;
  EXPECT_NE(testing::error_of([&] { options.check(); }).find("--obscura-exhaustive-max-images"), std::string::npos);
}

// An image of a place sees that place's landmarks: each a fixed random 16-D unit
// descriptor, observed with a little noise. The places' landmarks outnumber VLAD's
// clusters, so images of one place share their residuals to the cluster centres.
Features image_of(const cv::Mat& landmarks, std::mt19937& random) {
  std::normal_distribution<float> noise(0.0f, 0.02f);
  Features features;
  features.extractor = "rootsift";
  features.descriptor_kind = DescriptorKind::kFloat;
  features.descriptors = landmarks.clone();
  for (int i = 0; i < landmarks.rows; ++i) {
    for (int d = 0; d < landmarks.cols; ++d) features.descriptors.at<float>(i, d) += noise(random);
    features.keypoints.push_back({.x = static_cast<float>(i), .y = 1});
  }
  return features;
}

cv::Mat random_landmarks(int count, std::mt19937& random) {
  std::normal_distribution<float> value(0.0f, 1.0f);
  cv::Mat landmarks(count, 16, CV_32F);
  for (int i = 0; i < count; ++i) {
    for (int d = 0; d < 16; ++d) landmarks.at<float>(i, d) = value(random);
    landmarks.row(i) /= cv::norm(landmarks.row(i));
  }
  return landmarks;
}

TEST(ImagePairs, RetrievalPairsStayWithinAPlace) {
  std::mt19937 random(3);
  const std::vector<cv::Mat> places = {random_landmarks(300, random), random_landmarks(300, random)};
  std::vector<Features> images;
  for (int i = 0; i < 6; ++i) images.push_back(image_of(places[i % 2], random));
  const std::vector<std::pair<int, int>> pairs = retrieval_image_pairs(images, 2, 0);
  // Each image with the two others of its place: the two triangles {0,2,4} and {1,3,5}.
  EXPECT_EQ(pairs, (std::vector<std::pair<int, int>>{{0, 2}, {0, 4}, {1, 3}, {1, 5}, {2, 4}, {3, 5}}));
  EXPECT_THROW(retrieval_image_pairs(images, 0, 0), Error);
}

}  // namespace
}  // namespace obscura
