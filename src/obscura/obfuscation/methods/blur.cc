#include "obscura/obfuscation/methods/blur.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "obscura/obfuscation/methods/method.h"
#include "obscura/util/error.h"

namespace obscura {

double BlurOptions::effective_sigma() const {
  return sigma > 0 ? sigma : 0.3 * ((ksize - 1) * 0.5 - 1) + 0.8;
}

void BlurOptions::check() const {
  if (ksize < 3 || ksize % 2 == 0 || ksize > 1001) fail("blur: ksize {} must be odd, 3..1001", ksize);
  if (sigma < 0 || !std::isfinite(sigma)) fail("blur: sigma {} must be positive (or 0 for the default)", sigma);
}

BlurOptions BlurOptions::from_params(const Params& params) {
  BlurOptions options;
  options.ksize = params.get_int("ksize", options.ksize);
  options.sigma = params.get_double("sigma", options.sigma);
  options.exact = params.get_bool("exact", options.exact);
  params.check_all_used("blur");
  options.check();
  return options;
}

Params BlurOptions::to_params() const {
  Params params;
  params.set("ksize", std::to_string(ksize));
  params.set("sigma", fmt::format("{}", effective_sigma()));
  params.set("exact", exact ? "1" : "0");
  return params;
}

cv::Mat gaussian_blur(const cv::Mat& image, const BlurOptions& options) {
  options.check();
  const double sigma = options.effective_sigma();
  // The rate reduction: with sigma / factor >= 3 the Gaussian leaves nothing above the
  // reduced Nyquist frequency (attenuation below e^-44), so downsampling does not alias.
  const int factor = std::clamp(static_cast<int>(sigma / 3.0), 1, 8);
  const int small_width = (image.cols + factor - 1) / factor;
  const int small_height = (image.rows + factor - 1) / factor;
  if (options.exact || factor == 1 || small_width < 8 || small_height < 8) {
    cv::Mat blurred;
    cv::GaussianBlur(image, blurred, cv::Size(options.ksize, options.ksize), sigma, sigma,
                     cv::BORDER_REFLECT_101);
    return blurred;
  }
  // Variances the two resampling steps add, in full-resolution pixels: the f-sample box
  // of area averaging, and the triangle of bilinear interpolation.
  const double f = factor;
  const double box_variance = (f * f - 1.0) / 12.0;
  const double triangle_variance = f * f / 6.0;
  const double small_sigma = std::sqrt(std::max(sigma * sigma - box_variance - triangle_variance, 0.25)) / f;
  // Same truncation radius as the full kernel.
  const int small_radius = std::max(1, static_cast<int>(std::ceil((options.ksize / 2) / f)));
  cv::Mat small, blurred;
  cv::resize(image, small, cv::Size(small_width, small_height), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(small, small, cv::Size(2 * small_radius + 1, 2 * small_radius + 1), small_sigma,
                   small_sigma, cv::BORDER_REFLECT_101);
  cv::resize(small, blurred, image.size(), 0, 0, cv::INTER_LINEAR);
  return blurred;
}

namespace {

class BlurObfuscator : public Obfuscator {
 public:
  BlurObfuscator(ObfuscationScheme resolved, BlurOptions options)
      : Obfuscator(std::move(resolved)), options_(options) {}
  ObfuscatedImage apply(const cv::Mat& image, const ObfuscationContext&) const override {
    ObfuscatedImage result;
    result.image = gaussian_blur(to_bgr(image), options_);
    return result;
  }

 private:
  BlurOptions options_;
};

}  // namespace

MethodDefinition blur_method() {
  MethodDefinition method;
  method.info = {"blur",
                 "Gaussian blur (paper: ksize 41 / sigma 6.5 and ksize 81 / sigma 12.5). Invertible "
                 "by super-resolution: a baseline, not a privacy mechanism.",
                 PrivacyLevel::none,
                 {{"ksize", "81", "odd kernel size in pixels"},
                  {"sigma", "12.5", "Gaussian sigma; by default derived from ksize as OpenCV does (41: 6.5, 81: 12.5)"},
                  {"exact", "0", "1: full-resolution convolution (slower, same result within ~1 grey level)"}},
                 {},
                 {}};
  method.resolve = [](const Params& given) { return BlurOptions::from_params(given).to_params(); };
  method.create = [](const ObfuscationScheme& resolved, const std::filesystem::path&) {
    return std::make_unique<BlurObfuscator>(resolved, BlurOptions::from_params(resolved.params));
  };
  return method;
}

}  // namespace obscura
