// CLAHE: the same output as OpenCV's cv::CLAHE on real photos, at sizes the tiles do and
// do not divide, and the properties equalization promises on synthetic images.

#include "obscura/obfuscation/clahe.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

cv::Mat opencv_clahe(const cv::Mat& grey, double clip, int tiles_x, int tiles_y) {
  cv::Mat result;
  cv::createCLAHE(clip, cv::Size(tiles_x, tiles_y))->apply(grey, result);
  return result;
}

int differing_pixels(const cv::Mat& a, const cv::Mat& b) { return cv::countNonZero(a != b); }

TEST(Clahe, MatchesOpenCvOnRealPhotosAtManySizes) {
  OBSCURA_REQUIRE_DATA();
  cv::Mat grey;
  cv::cvtColor(read_image(testing::shared_data_dir() / "lund/images/01.jpg"), grey, cv::COLOR_BGR2GRAY);
  for (const cv::Size size : {cv::Size(1600, 1200), cv::Size(1001, 777), cv::Size(640, 480), cv::Size(37, 5)}) {
    cv::Mat resized;
    cv::resize(grey, resized, size, 0, 0, cv::INTER_AREA);
    for (const double clip : {2.0, 0.5, 40.0}) {
      for (const auto& [tiles_x, tiles_y] : {std::pair{8, 8}, std::pair{3, 5}}) {
        const cv::Mat ours = clahe_equalize(resized, clip, tiles_x, tiles_y);
        ASSERT_EQ(ours.size(), resized.size());
        EXPECT_EQ(differing_pixels(ours, opencv_clahe(resized, clip, tiles_x, tiles_y)), 0)
            << size << " clip " << clip << " tiles " << tiles_x << "x" << tiles_y;
      }
    }
  }
}

TEST(Clahe, MatchesOpenCvOnSyntheticImages) {
  // A gradient with noise: every grey level, flat tiles, and a tiny image.
  cv::Mat ramp(300, 401, CV_8UC1);
  for (int y = 0; y < ramp.rows; ++y) {
    for (int x = 0; x < ramp.cols; ++x) ramp.at<uint8_t>(y, x) = static_cast<uint8_t>((x * 255) / ramp.cols);
  }
  cv::Mat noise(ramp.size(), CV_8UC1);
  cv::setRNGSeed(7);
  cv::randn(noise, 0, 10);
  const cv::Mat noisy = ramp + noise;
  const cv::Mat flat(120, 160, CV_8UC1, cv::Scalar(90));
  const cv::Mat tiny(1, 1, CV_8UC1, cv::Scalar(200));
  for (const cv::Mat& image : {ramp, noisy, flat, tiny}) {
    EXPECT_EQ(differing_pixels(clahe_equalize(image, 2.0, 8, 8), opencv_clahe(image, 2.0, 8, 8)), 0) << image.size();
  }
}

TEST(Clahe, StretchesLowContrastAndKeepsOrderWithinATile) {
  // One tile, no clipping: plain histogram equalization, so a dim ramp spreads over the
  // full range and stays monotone.
  cv::Mat dim(64, 256, CV_8UC1);
  for (int y = 0; y < dim.rows; ++y) {
    for (int x = 0; x < dim.cols; ++x) dim.at<uint8_t>(y, x) = static_cast<uint8_t>(100 + x / 16);
  }
  const cv::Mat equalized = clahe_equalize(dim, 0, 1, 1);
  double low, high;
  cv::minMaxLoc(equalized, &low, &high);
  EXPECT_LT(low, 20);
  EXPECT_EQ(high, 255);
  for (int x = 1; x < dim.cols; ++x) EXPECT_GE(equalized.at<uint8_t>(10, x), equalized.at<uint8_t>(10, x - 1));
}

TEST(Clahe, RejectsBadInput) {
  const cv::Mat colour(10, 10, CV_8UC3, cv::Scalar::all(0));
  EXPECT_THROW(clahe_equalize(colour, 2, 8, 8), Error);
  EXPECT_THROW(clahe_equalize(cv::Mat(), 2, 8, 8), Error);
  const cv::Mat grey(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(clahe_equalize(grey, 2, 0, 8), Error);
  EXPECT_THROW(clahe_equalize(grey, -1, 8, 8), Error);
}

}  // namespace
}  // namespace obscura
