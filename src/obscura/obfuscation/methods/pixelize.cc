#include "obscura/obfuscation/methods/pixelize.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "obscura/obfuscation/methods/method.h"
#include "obscura/util/error.h"

namespace obscura {

void PixelizeOptions::check() const {
  if (factor < 2 || factor > 1000) fail("pixelize: factor {} must be 2..1000", factor);
}

PixelizeOptions PixelizeOptions::from_params(const Params& params) {
  PixelizeOptions options;
  options.factor = params.get_int("factor", options.factor);
  params.check_all_used("pixelize");
  options.check();
  return options;
}

Params PixelizeOptions::to_params() const {
  Params params;
  params.set("factor", std::to_string(factor));
  return params;
}

cv::Mat pixelize(const cv::Mat& image, const PixelizeOptions& options) {
  options.check();
  const cv::Size small(std::max(1, static_cast<int>(std::lround(image.cols / double(options.factor)))),
                       std::max(1, static_cast<int>(std::lround(image.rows / double(options.factor)))));
  cv::Mat reduced, result;
  cv::resize(image, reduced, small, 0, 0, cv::INTER_AREA);
  // NEAREST_EXACT samples at pixel centres, so blocks are aligned and equally sized.
  cv::resize(reduced, result, image.size(), 0, 0, cv::INTER_NEAREST_EXACT);
  return result;
}

namespace {

class PixelizeObfuscator : public Obfuscator {
 public:
  PixelizeObfuscator(ObfuscationScheme resolved, PixelizeOptions options)
      : Obfuscator(std::move(resolved)), options_(options) {}
  ObfuscatedImage apply(const cv::Mat& image, const ObfuscationContext&) const override {
    ObfuscatedImage result;
    result.image = pixelize(to_bgr(image), options_);
    return result;
  }

 private:
  PixelizeOptions options_;
};

}  // namespace

MethodDefinition pixelize_method() {
  MethodDefinition method;
  method.info = {"pixelize",
                 "Area downsampling by `factor` then nearest-neighbour upsampling (paper: 10 and 20). "
                 "Invertible by super-resolution: a baseline.",
                 PrivacyLevel::none,
                 {{"factor", "20", "downsampling factor (block size in pixels)"}},
                 {},
                 {}};
  method.resolve = [](const Params& given) { return PixelizeOptions::from_params(given).to_params(); };
  method.create = [](const ObfuscationScheme& resolved, const std::filesystem::path&) {
    return std::make_unique<PixelizeObfuscator>(resolved, PixelizeOptions::from_params(resolved.params));
  };
  return method;
}

}  // namespace obscura
