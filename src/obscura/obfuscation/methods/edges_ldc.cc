#include <algorithm>
#include <cmath>
#include <memory>

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>

#include "obscura/detection/letterbox.h"
#include "obscura/detection/net_pool.h"
#include "obscura/obfuscation/methods/method.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/resources.h"

namespace obscura {
namespace {

constexpr const char* kLdcModel = "ldc_480x640.onnx";
constexpr const char* kFusedOutput = "280";
const cv::Size kLdcInput(640, 480);
constexpr int kMinCoveredSide = 8;

struct LdcOptions {
  double threshold = 0.6;  // edge probability that counts as an edge
  bool thin = true;        // thin to one-pixel lines (Zhang-Suen)

  static LdcOptions from_params(const Params& params) {
    LdcOptions options;
    options.threshold = params.get_double("threshold", options.threshold);
    options.thin = params.get_bool("thin", options.thin);
    params.check_all_used("edges-ldc");
    if (!(options.threshold > 0 && options.threshold < 1)) fail("edges-ldc: threshold {} must be in (0, 1)", options.threshold);
    return options;
  }

  Params to_params() const {
    Params params;
    params.set("threshold", fmt::format("{}", threshold));
    params.set("thin", thin ? "1" : "0");
    return params;
  }
};

class LdcObfuscator : public Obfuscator {
 public:
  LdcObfuscator(ObfuscationScheme resolved, LdcOptions options, const std::filesystem::path& models_dir)
      : Obfuscator(std::move(resolved)),
        options_(options),
        nets_([bytes = std::make_shared<std::string>(read_file(locate_model(kLdcModel, models_dir)))] {
          cv::dnn::Net net = cv::dnn::readNetFromONNX(bytes->data(), bytes->size());
          net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
          return net;
        }) {
    nets_.acquire();
  }

  ObfuscatedImage apply(const cv::Mat& input, const ObfuscationContext&) const override {
    const cv::Mat image = to_bgr(input);
    // Letterbox keeps the aspect ratio; the padding repeats the border pixels instead of
    // black so that no edge appears where the image ends.
    const Letterbox boxed = letterbox(image, kLdcInput);
    const cv::Size used(std::min(kLdcInput.width, static_cast<int>(std::lround(image.cols * boxed.scale))),
                        std::min(kLdcInput.height, static_cast<int>(std::lround(image.rows * boxed.scale))));
    // A very elongated image would cover only a sliver of the network input, and an empty
    // one none at all (OpenCV then asserts deep inside resize).
    if (used.width < kMinCoveredSide || used.height < kMinCoveredSide) {
      fail("edges-ldc: a {}x{} image is too elongated for the {}x{} network input (it would cover {}x{} pixels; "
           "each side needs at least {})",
           image.cols, image.rows, kLdcInput.width, kLdcInput.height, used.width, used.height, kMinCoveredSide);
    }
    cv::Mat canvas;
    cv::copyMakeBorder(boxed.image(cv::Rect(cv::Point(0, 0), used)), canvas, 0, kLdcInput.height - used.height, 0,
                       kLdcInput.width - used.width, cv::BORDER_REPLICATE);
    const cv::Mat blob = cv::dnn::blobFromImage(canvas, 1.0, cv::Size(), cv::Scalar(103.939, 116.779, 123.68),
                                                /*swapRB=*/false, /*crop=*/false, CV_32F);
    cv::Mat logits;
    {
      auto net = nets_.acquire();
      net->setInput(blob);
      logits = net->forward(kFusedOutput);
    }
    if (logits.total() != static_cast<size_t>(kLdcInput.area())) fail("edges-ldc: {} gave an unexpected output shape", kLdcModel);
    const cv::Mat fused(kLdcInput, CV_32F, logits.ptr<float>());
    // Threshold the logit instead of taking a sigmoid per pixel: same decision.
    const float logit_threshold = static_cast<float>(std::log(options_.threshold / (1 - options_.threshold)));
    cv::Mat probability;
    cv::resize(fused(cv::Rect(cv::Point(0, 0), used)), probability, image.size(), 0, 0, cv::INTER_LINEAR);
    cv::Mat edges = probability > logit_threshold;
    if (options_.thin) cv::ximgproc::thinning(edges, edges, cv::ximgproc::THINNING_ZHANGSUEN);
    ObfuscatedImage result;
    result.image = 255 - edges;
    result.two_valued = true;
    return result;
  }

 private:
  LdcOptions options_;
  NetPool<cv::dnn::Net> nets_;
};

}  // namespace

MethodDefinition edges_ldc_method() {
  MethodDefinition method;
  method.info = {"edges-ldc",
                 "Learned edges (LDC, BIPED weights, 480x640 network input, letterboxed), thresholded and "
                 "thinned to one-pixel black lines on white at the input size. Stands in for the paper's "
                 "DiffusionEdge; keeps detail, so not automatically private.",
                 PrivacyLevel::none,
                 {{"threshold", "0.6", "edge probability threshold"},
                  {"thin", "1", "1: thin edges to one pixel (Zhang-Suen)"}},
                 {kLdcModel},
                 {}};
  method.resolve = [](const Params& given) { return LdcOptions::from_params(given).to_params(); };
  method.create = [](const ObfuscationScheme& resolved, const std::filesystem::path& models_dir) {
    return std::make_unique<LdcObfuscator>(resolved, LdcOptions::from_params(resolved.params), models_dir);
  };
  return method;
}

}  // namespace obscura
