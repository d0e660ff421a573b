#include "obscura/obfuscation/methods/canny.h"

#include <opencv2/imgproc.hpp>

#include "obscura/obfuscation/canny_detector.h"
#include "obscura/obfuscation/clahe.h"
#include "obscura/obfuscation/methods/method.h"
#include "obscura/util/error.h"

namespace obscura {

void CannyOptions::check() const {
  if (!(low >= 0 && high >= low)) fail("canny: thresholds must satisfy 0 <= low <= high (got {}, {})", low, high);
  if (!(clahe_clip >= 0 && clahe_clip <= 100)) fail("canny: clahe_clip {} must be 0..100", clahe_clip);
  if (clahe_tiles < 1 || clahe_tiles > 64) fail("canny: clahe_tiles {} must be 1..64", clahe_tiles);
}

CannyOptions CannyOptions::from_params(const Params& params) {
  CannyOptions options;
  options.low = params.get_double("low", options.low);
  options.high = params.get_double("high", options.high);
  options.clahe_clip = params.get_double("clahe_clip", options.clahe_clip);
  options.clahe_tiles = params.get_int("clahe_tiles", options.clahe_tiles);
  params.check_all_used("canny");
  options.check();
  return options;
}

Params CannyOptions::to_params() const {
  Params params;
  params.set("low", fmt::format("{}", low));
  params.set("high", fmt::format("{}", high));
  params.set("clahe_clip", fmt::format("{}", clahe_clip));
  params.set("clahe_tiles", std::to_string(clahe_tiles));
  return params;
}

cv::Mat canny_edges(const cv::Mat& image, const CannyOptions& options) {
  options.check();
  // Intermediate images are kept per thread: at 1600x1200 fresh ones cost a third of the
  // run time in page faults.
  thread_local cv::Mat grey_buffer, equalized_buffer;
  cv::Mat grey = image;
  if (image.channels() != 1) {
    cv::cvtColor(image, grey_buffer, cv::COLOR_BGR2GRAY);
    grey = grey_buffer;
  }
  cv::Mat equalized = grey;
  if (options.clahe_clip > 0) {
    clahe_equalize(grey, options.clahe_clip, options.clahe_tiles, options.clahe_tiles, equalized_buffer);
    equalized = equalized_buffer;
  }
  CannyEdgeOptions edges;
  edges.low = options.low;
  edges.high = options.high;
  edges.gaussian_3x3 = true;
  edges.edge_value = 0;
  edges.background_value = 255;
  return canny_edges_l1(equalized, edges);
}

namespace {

class CannyObfuscator : public Obfuscator {
 public:
  CannyObfuscator(ObfuscationScheme resolved, CannyOptions options)
      : Obfuscator(std::move(resolved)), options_(options) {}
  ObfuscatedImage apply(const cv::Mat& image, const ObfuscationContext&) const override {
    ObfuscatedImage result;
    // Grey input goes straight to the detector instead of through a BGR copy.
    const bool grey = image.type() == CV_8UC1;
    result.image = canny_edges(grey ? image : to_bgr(image), options_);
    result.two_valued = true;
    return result;
  }

 private:
  CannyOptions options_;
};

}  // namespace

MethodDefinition canny_method() {
  MethodDefinition method;
  method.info = {"canny",
                 "Canny edges on a CLAHE-equalized grey image (L1 gradient, Gaussian and Sobel 3x3), "
                 "black on white. Keeps fine detail such as large text: not automatically private.",
                 PrivacyLevel::none,
                 {{"low", "100", "lower hysteresis threshold"},
                  {"high", "200", "upper hysteresis threshold"},
                  {"clahe_clip", "2", "CLAHE clip limit (0: no CLAHE)"},
                  {"clahe_tiles", "8", "CLAHE tiles per side"}},
                 {},
                 {}};
  method.resolve = [](const Params& given) { return CannyOptions::from_params(given).to_params(); };
  method.create = [](const ObfuscationScheme& resolved, const std::filesystem::path&) {
    return std::make_unique<CannyObfuscator>(resolved, CannyOptions::from_params(resolved.params));
  };
  return method;
}

}  // namespace obscura
