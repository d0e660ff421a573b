#include "obscura/privacy/image_quality.h"

#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "obscura/util/error.h"

namespace obscura {
namespace {

cv::Mat luminance(const cv::Mat& image, const char* which) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    fail("image quality: {} image must be 8-bit grey or BGR", which);
  }
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image;
  }
  cv::Mat values;
  grey.convertTo(values, CV_64F);
  return values;
}

void check_sizes(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size()) {
    fail("image quality: images differ in size ({}x{} and {}x{})", a.cols, a.rows, b.cols, b.rows);
  }
}

}  // namespace

double psnr(const cv::Mat& a, const cv::Mat& b) {
  check_sizes(a, b);
  const cv::Mat difference = luminance(a, "first") - luminance(b, "second");
  const double mse = cv::mean(difference.mul(difference))[0];
  if (mse == 0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

double ssim(const cv::Mat& a, const cv::Mat& b) {
  check_sizes(a, b);
  const cv::Mat x = luminance(a, "first"), y = luminance(b, "second");
  const auto window = [](const cv::Mat& m) {
    cv::Mat smoothed;
    cv::GaussianBlur(m, smoothed, cv::Size(11, 11), 1.5, 1.5, cv::BORDER_REFLECT);
    return smoothed;
  };
  const double c1 = std::pow(0.01 * 255, 2), c2 = std::pow(0.03 * 255, 2);
  const cv::Mat mean_x = window(x), mean_y = window(y);
  const cv::Mat mean_xx = mean_x.mul(mean_x), mean_yy = mean_y.mul(mean_y), mean_xy = mean_x.mul(mean_y);
  const cv::Mat var_x = window(x.mul(x)) - mean_xx;
  const cv::Mat var_y = window(y.mul(y)) - mean_yy;
  const cv::Mat covariance = window(x.mul(y)) - mean_xy;
  cv::Mat numerator = (2 * mean_xy + c1).mul(2 * covariance + c2);
  cv::Mat denominator = (mean_xx + mean_yy + c1).mul(var_x + var_y + c2);
  cv::Mat map;
  cv::divide(numerator, denominator, map);
  return cv::mean(map)[0];
}

}  // namespace obscura
