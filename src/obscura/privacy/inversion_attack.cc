#include "obscura/privacy/inversion_attack.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "obscura/util/error.h"

namespace obscura {

void InversionOptions::check() const {
  if (!(noise_to_signal > 0 && noise_to_signal < 1)) {
    fail("inversion attack: noise_to_signal {} must be in (0, 1)", noise_to_signal);
  }
}

cv::Mat wiener_deblur(const cv::Mat& image, double sigma, double noise_to_signal) {
  if (image.empty() || image.depth() != CV_8U) fail("Wiener deblurring: expected an 8-bit image");
  if (!(sigma > 0)) fail("Wiener deblurring: sigma {} must be positive", sigma);
  const int margin = static_cast<int>(std::ceil(3 * sigma));
  const int rows = cv::getOptimalDFTSize(image.rows + 2 * margin);
  const int cols = cv::getOptimalDFTSize(image.cols + 2 * margin);
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, margin, rows - image.rows - margin, margin, cols - image.cols - margin,
                     cv::BORDER_REFLECT_101);
  // The Gaussian's transfer function, exp(-2 pi^2 sigma^2 f^2) with f in cycles per pixel,
  // real and symmetric; the Wiener filter is H / (H^2 + NSR).
  const double k = 2 * std::numbers::pi * std::numbers::pi * sigma * sigma;
  cv::Mat gain(rows, cols, CV_32F);
  for (int v = 0; v < rows; ++v) {
    const double fv = std::min(v, rows - v) / static_cast<double>(rows);
    for (int u = 0; u < cols; ++u) {
      const double fu = std::min(u, cols - u) / static_cast<double>(cols);
      const double h = std::exp(-k * (fu * fu + fv * fv));
      gain.at<float>(v, u) = static_cast<float>(h / (h * h + noise_to_signal));
    }
  }
  cv::Mat gain_complex;
  cv::merge(std::vector<cv::Mat>{gain, gain}, gain_complex);
  std::vector<cv::Mat> channels;
  cv::split(padded, channels);
  for (cv::Mat& channel : channels) {
    cv::Mat values, spectrum;
    channel.convertTo(values, CV_32F);
    cv::dft(values, spectrum, cv::DFT_COMPLEX_OUTPUT);
    spectrum = spectrum.mul(gain_complex);
    cv::dft(spectrum, values, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
    values(cv::Rect(margin, margin, image.cols, image.rows)).convertTo(channel, CV_8U);
  }
  cv::Mat restored;
  cv::merge(channels, restored);
  return restored;
}

cv::Mat upsample_pixelized(const cv::Mat& image, int factor) {
  if (image.empty()) fail("pixelization attack: empty image");
  if (factor < 2) fail("pixelization attack: factor {} must be >= 2", factor);
  // The block grid obfuscation/pixelize.cc uses.
  const cv::Size blocks(std::max(1, static_cast<int>(std::lround(image.cols / double(factor)))),
                        std::max(1, static_cast<int>(std::lround(image.rows / double(factor)))));
  cv::Mat samples, upsampled;
  cv::resize(image, samples, blocks, 0, 0, cv::INTER_AREA);
  cv::resize(samples, upsampled, image.size(), 0, 0, cv::INTER_CUBIC);
  return upsampled;
}

Reconstruction invert_obfuscation(const ObfuscationScheme& resolved, const cv::Mat& obfuscated,
                                  const InversionOptions& options) {
  options.check();
  if (resolved.method == "blur") {
    const double sigma = resolved.params.get_double("sigma", 0);
    if (!(sigma > 0)) fail("inversion attack: blur scheme {} has no resolved sigma", resolved.to_string());
    return {"wiener", wiener_deblur(obfuscated, sigma, options.noise_to_signal)};
  }
  if (resolved.method == "pixelize") {
    const int factor = resolved.params.get_int("factor", 0);
    return {"bicubic", upsample_pixelized(obfuscated, factor)};
  }
  return {"none", obfuscated.clone()};
}

}  // namespace obscura
