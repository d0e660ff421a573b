#include "obscura/obfuscation/watershed.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace obscura {
namespace {

// Two flat colours meeting at column 40 of a 100 x 30 image.
cv::Mat two_colour_image() {
  cv::Mat image(30, 100, CV_8UC3, cv::Scalar(40, 60, 200));
  image.colRange(40, 100).setTo(cv::Scalar(200, 180, 30));
  return image;
}

TEST(Watershed, TheGradientPeaksOnTheEdge) {
  const LabImage lab = lab_and_gradient(two_colour_image(), 1.0);
  const float* row = lab.gradient.ptr<float>(15);
  int peak = 0;
  for (int x = 1; x < lab.gradient.cols; ++x) {
    if (row[x] > row[peak]) peak = x;
  }
  EXPECT_TRUE(peak == 39 || peak == 40) << peak;
  EXPECT_LT(row[10], 0.01f * row[peak]);
}

TEST(Watershed, FloodsFromTwoSeedsMeetOnTheRidge) {
  const cv::Mat image = two_colour_image();
  const std::vector<uint16_t> level = flooding_levels(lab_and_gradient(image, 1.0).gradient);
  for (const SeedStart start : {SeedStart::at_own_level, SeedStart::at_once}) {
    cv::Mat labels(image.size(), CV_32S, cv::Scalar(-1));
    labels.at<int>(15, 5) = 0;
    labels.at<int>(15, 90) = 1;
    flood(level, {15 * image.cols + 5, 15 * image.cols + 90}, start, labels);
    for (int y = 0; y < labels.rows; ++y) {
      for (int x = 0; x < labels.cols; ++x) {
        ASSERT_EQ(labels.at<int>(y, x), x < 40 ? 0 : 1) << "at (" << x << ", " << y << ")";
      }
    }
  }
}

TEST(Watershed, LevelsByStripsEqualThoseOfTheWholeImage) {
  // Taller than several strips, with structure crossing the strips' seams.
  cv::Mat image(300, 200, CV_8UC3);
  cv::RNG rng(3);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(image, image, cv::Size(), 3.0);
  cv::circle(image, {100, 128}, 50, cv::Scalar(250, 20, 20), -1);
  for (const double smoothing : {0.0, 1.0, 2.0}) {
    EXPECT_EQ(flooding_levels_by_strips(image, smoothing),
              flooding_levels(lab_and_gradient(image, smoothing).gradient))
        << "smoothing " << smoothing;
  }
}

}  // namespace
}  // namespace obscura
