// The Canny detector: the same edges as cv::Canny (L1, Sobel 3) on real photos and noise,
// and edges where a synthetic scene has them.

#include "obscura/obfuscation/canny_detector.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

cv::Mat opencv_canny(const cv::Mat& grey, double low, double high) {
  cv::Mat edges;
  cv::Canny(grey, edges, low, high, 3, /*L2gradient=*/false);
  return edges;
}

int differing_pixels(const cv::Mat& a, const cv::Mat& b) { return cv::countNonZero(a != b); }

cv::Mat ours(const cv::Mat& grey, double low, double high, bool gaussian_3x3 = false) {
  CannyEdgeOptions options;
  options.low = low;
  options.high = high;
  options.gaussian_3x3 = gaussian_3x3;
  return canny_edges_l1(grey, options);
}

TEST(CannyDetector, MatchesOpenCvOnRealPhotos) {
  OBSCURA_REQUIRE_DATA();
  for (const char* name : {"lund/images/01.jpg", "strecha/fountain-P11/images/0005.jpg"}) {
    cv::Mat grey;
    cv::cvtColor(read_image(testing::shared_data_dir() / name), grey, cv::COLOR_BGR2GRAY);
    cv::resize(grey, grey, cv::Size(1200, 800), 0, 0, cv::INTER_AREA);
    cv::GaussianBlur(grey, grey, cv::Size(3, 3), 0);
    for (const auto& [low, high] : {std::pair{100.0, 200.0}, std::pair{20.5, 60.9}, std::pair{300.0, 300.0}}) {
      const cv::Mat reference = opencv_canny(grey, low, high);
      ASSERT_GT(cv::countNonZero(reference), 300) << name;
      EXPECT_EQ(differing_pixels(ours(grey, low, high), reference), 0) << name << " " << low << "/" << high;
    }
  }
}

TEST(CannyDetector, MatchesOpenCvOnNoiseAndSmallImages) {
  cv::setRNGSeed(3);
  for (const cv::Size size : {cv::Size(333, 211), cv::Size(17, 3), cv::Size(1, 9), cv::Size(1, 1)}) {
    cv::Mat noise(size, CV_8UC1);
    cv::randu(noise, 0, 256);
    EXPECT_EQ(differing_pixels(ours(noise, 150, 400), opencv_canny(noise, 150, 400)), 0) << size;
  }
}

TEST(CannyDetector, FusedGaussianMatchesOpenCvsBlurThenCanny) {
  cv::setRNGSeed(4);
  for (const cv::Size size :
       {cv::Size(640, 480), cv::Size(33, 7), cv::Size(2, 2), cv::Size(1, 5), cv::Size(6, 1), cv::Size(1, 1)}) {
    cv::Mat noise(size, CV_8UC1), smoothed;
    cv::randu(noise, 0, 256);
    cv::GaussianBlur(noise, smoothed, cv::Size(3, 3), 0);
    EXPECT_EQ(differing_pixels(ours(noise, 40, 90, true), opencv_canny(smoothed, 40, 90)), 0) << size;
  }
  OBSCURA_REQUIRE_DATA();
  cv::Mat grey, smoothed;
  cv::cvtColor(read_image(testing::shared_data_dir() / "lund/images/01.jpg"), grey, cv::COLOR_BGR2GRAY);
  cv::GaussianBlur(grey, smoothed, cv::Size(3, 3), 0);
  const cv::Mat reference = opencv_canny(smoothed, 100, 200);
  ASSERT_GT(cv::countNonZero(reference), 1000);
  EXPECT_EQ(differing_pixels(ours(grey, 100, 200, true), reference), 0);
}

TEST(CannyDetector, FindsTheOutlineOfASquareInTheRequestedColours) {
  cv::Mat image(100, 120, CV_8UC1, cv::Scalar(40));
  cv::rectangle(image, cv::Rect(30, 20, 50, 40), cv::Scalar(220), cv::FILLED);
  CannyEdgeOptions black_on_white;
  black_on_white.edge_value = 0;
  black_on_white.background_value = 255;
  const cv::Mat edges = canny_edges_l1(image, black_on_white);
  // Every side of the square carries an edge within a pixel of the step; far from it, none.
  for (int y = 25; y < 55; ++y) {
    EXPECT_EQ(std::min(edges.at<uint8_t>(y, 29), edges.at<uint8_t>(y, 30)), 0) << "left side, row " << y;
    EXPECT_EQ(std::min(edges.at<uint8_t>(y, 79), edges.at<uint8_t>(y, 80)), 0) << "right side, row " << y;
  }
  for (int x = 35; x < 75; ++x) {
    EXPECT_EQ(std::min(edges.at<uint8_t>(19, x), edges.at<uint8_t>(20, x)), 0) << "top side, column " << x;
  }
  cv::Mat far_from_square(edges.size(), CV_8UC1, cv::Scalar(255));
  cv::rectangle(far_from_square, cv::Rect(27, 17, 56, 46), cv::Scalar(0), cv::FILLED);
  EXPECT_EQ(cv::countNonZero((edges == 0) & (far_from_square == 255)), 0);
  // A step below the low threshold leaves no edge at all.
  cv::Mat faint(60, 60, CV_8UC1, cv::Scalar(100));
  cv::rectangle(faint, cv::Rect(20, 20, 20, 20), cv::Scalar(110), cv::FILLED);
  EXPECT_EQ(cv::countNonZero(ours(faint, 100, 200)), 0);
}

TEST(CannyDetector, RejectsBadInput) {
  EXPECT_THROW(ours(cv::Mat(), 1, 2), Error);
  EXPECT_THROW(ours(cv::Mat(5, 5, CV_8UC3, cv::Scalar::all(0)), 1, 2), Error);
  EXPECT_THROW(ours(cv::Mat(5, 5, CV_8UC1, cv::Scalar(0)), 3, 2), Error);
}

}  // namespace
}  // namespace obscura
