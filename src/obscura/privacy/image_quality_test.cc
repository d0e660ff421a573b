#include "obscura/privacy/image_quality.h"

#include <cmath>

#include <gtest/gtest.h>

#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

cv::Mat noisy(const cv::Mat& image, double sigma, uint64_t seed) {
  Random random(seed);
  cv::Mat out = image.clone();
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x)
      out.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(out.at<uint8_t>(y, x) + sigma * random.normal());
  return out;
}

// 4-pixel squares of grey levels 40 and 200: texture at every window position.
cv::Mat checkerboard(int rows, int cols) {
  cv::Mat image(rows, cols, CV_8UC1);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) image.at<uint8_t>(y, x) = ((x / 4 + y / 4) % 2) ? 200 : 40;
  return image;
}

TEST(ImageQuality, PsnrOfAKnownError) {
  const cv::Mat a(50, 60, CV_8UC1, cv::Scalar(100)), b(50, 60, CV_8UC1, cv::Scalar(110));
  EXPECT_NEAR(psnr(a, b), 10 * std::log10(255.0 * 255.0 / 100.0), 1e-9);
  EXPECT_TRUE(std::isinf(psnr(a, a)));
  // Colour is compared by luminance.
  const cv::Mat colour(50, 60, CV_8UC3, cv::Scalar(100, 100, 100));
  EXPECT_TRUE(std::isinf(psnr(colour, a)));
}

TEST(ImageQuality, SsimIsOneForIdenticalAndFallsWithNoise) {
  const cv::Mat image = checkerboard(80, 100);
  EXPECT_NEAR(ssim(image, image), 1.0, 1e-12);
  const double slight = ssim(image, noisy(image, 5, 1));
  const double heavy = ssim(image, noisy(image, 40, 2));
  EXPECT_LT(slight, 1.0);
  EXPECT_GT(slight, heavy);
  EXPECT_GT(heavy, -1.0);
  // A constant image keeps the mean but none of the structure.
  EXPECT_LT(ssim(image, cv::Mat(80, 100, CV_8UC1, cv::Scalar(cv::mean(image)[0]))), 0.1);
}

TEST(ImageQuality, RejectsMismatchedImages) {
  const cv::Mat a(10, 10, CV_8UC1, cv::Scalar(0)), b(10, 11, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(psnr(a, b), Error);
  EXPECT_THROW(ssim(a, b), Error);
  EXPECT_THROW(psnr(cv::Mat(), cv::Mat()), Error);
  EXPECT_THROW(ssim(cv::Mat(10, 10, CV_32F, cv::Scalar(0)), cv::Mat(10, 10, CV_32F, cv::Scalar(0))), Error);
}

}  // namespace
}  // namespace obscura
