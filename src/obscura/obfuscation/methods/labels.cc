#include <memory>

#include "obscura/detection/text_detector.h"
#include "obscura/obfuscation/label_directory.h"
#include "obscura/obfuscation/connected_segments.h"
#include "obscura/obfuscation/label_rendering.h"
#include "obscura/obfuscation/methods/method.h"
#include "obscura/util/random.h"
#include "obscura/obfuscation/text_filter.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

struct LabelsOptions {
  std::string dir;
  std::string render = "borders";
  int thickness = 0;
  bool text_filter = false;

  static LabelsOptions from_params(const Params& params) {
    LabelsOptions options;
    options.dir = params.get_string("dir", "");
    options.render = params.get_choice("render", options.render, {"semantic", "random", "borders"});
    options.thickness = params.get_int("thickness", options.thickness);
    options.text_filter = params.get_bool("text-filter", options.text_filter);
    params.check_all_used("labels");
    if (options.dir.empty()) fail("labels: parameter 'dir' (the folder of label maps) is required");
    if (options.thickness < 0 || options.thickness > 16) fail("labels: thickness {} must be 0..16", options.thickness);
    return options;
  }

  Params to_params() const {
    Params params;
    params.set("dir", dir);
    params.set("render", render);
    params.set("thickness", std::to_string(thickness));
    params.set("text-filter", text_filter ? "1" : "0");
    return params;
  }
};

class LabelsObfuscator : public Obfuscator {
 public:
  LabelsObfuscator(ObfuscationScheme resolved, LabelsOptions options, const std::filesystem::path& models_dir)
      : Obfuscator(std::move(resolved)), options_(std::move(options)), directory_(options_.dir) {
    if (options_.text_filter) text_ = std::make_unique<TextDetector>(models_dir);
  }

  ObfuscatedImage apply(const cv::Mat& input, const ObfuscationContext& context) const override {
    const cv::Mat image = to_bgr(input);
    const int thickness = options_.thickness > 0 ? options_.thickness : default_border_thickness(image.size());
    cv::Mat classes = directory_.load(context.image_name, image.size());
    ObfuscatedImage result;
    if (text_) result.mask = fill_text_regions(classes, text_->detect(image), text_filter_margin(image.size()));
    result.labels = relabel_connected(classes);
    if (options_.render == "borders") {
      result.image = render_borders(classes, thickness);
      result.two_valued = true;
    } else if (options_.render == "semantic") {
      result.image = render_label_colours(classes);
    } else {
      result.image = render_random_colours(result.labels, image_seed(context.seed, context.image_name));
    }
    return result;
  }

 private:
  LabelsOptions options_;
  LabelDirectory directory_;
  std::unique_ptr<TextDetector> text_;
};

}  // namespace

MethodDefinition labels_method() {
  MethodDefinition method;
  method.info = {
      "labels",
      "Renders label maps made elsewhere (SAM / SAM2 masks, Mask2Former classes): one 8/16-bit PNG "
      "or TIFF per image in dir, matched by name (sub/a.jpg -> DIR/sub/a.png).",
      PrivacyLevel::whole_image,
      {{"dir", "", "folder of label maps (required)", true},
       {"render", "borders", "semantic (fixed colour per label value) | random (random colour per "
                             "connected segment) | borders (two-valued outlines)"},
       {"thickness", "0", "border width in px; 0: 1 px per 1000 px of the long side"},
       {"text-filter", "0", "1: detect text (PP-OCRv4) and give each text region one label"}},
      {TextDetector::kModelFile},
      {"a label map of another size but the same aspect ratio is resized with nearest neighbour"}};
  method.resolve = [](const Params& given) { return LabelsOptions::from_params(given).to_params(); };
  method.create = [](const ObfuscationScheme& resolved, const std::filesystem::path& models_dir) {
    return std::make_unique<LabelsObfuscator>(resolved, LabelsOptions::from_params(resolved.params), models_dir);
  };
  return method;
}

}  // namespace obscura
