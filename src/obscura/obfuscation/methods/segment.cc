#include <memory>

#include "obscura/detection/text_detector.h"
#include "obscura/obfuscation/connected_segments.h"
#include "obscura/obfuscation/label_rendering.h"
#include "obscura/obfuscation/methods/method.h"
#include "obscura/util/random.h"
#include "obscura/obfuscation/segmenter.h"
#include "obscura/obfuscation/text_filter.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

struct SegmentOptions {
  Granularity granularity = Granularity::fine;
  std::string render = "borders";
  int thickness = 0;  // 0: default_border_thickness()
  bool text_filter = false;
  SegmenterOptions segmenter;

  static SegmentOptions from_params(const Params& params) {
    SegmentOptions options;
    options.granularity = parse_granularity(params.get_choice("granularity", "fine", {"coarse", "fine"}));
    options.segmenter = SegmenterOptions::preset(options.granularity);
    options.render = params.get_choice("render", options.render, {"masks", "borders"});
    options.thickness = params.get_int("thickness", options.thickness);
    options.text_filter = params.get_bool("text-filter", options.text_filter);
    options.segmenter.working_size = params.get_int("working_size", options.segmenter.working_size);
    options.segmenter.merge_threshold = params.get_double("threshold", options.segmenter.merge_threshold);
    options.segmenter.min_area = params.get_double("min_area", options.segmenter.min_area);
    options.segmenter.input_resolution_borders =
        params.get_bool("input_borders", options.segmenter.input_resolution_borders);
    params.check_all_used("segment");
    if (options.thickness < 0 || options.thickness > 16) fail("segment: thickness {} must be 0..16", options.thickness);
    options.segmenter.check();
    return options;
  }

  Params to_params() const {
    Params params;
    params.set("granularity", std::string(granularity_name(granularity)));
    params.set("render", render);
    params.set("thickness", std::to_string(thickness));
    params.set("text-filter", text_filter ? "1" : "0");
    params.set("working_size", std::to_string(segmenter.working_size));
    params.set("threshold", fmt::format("{}", segmenter.merge_threshold));
    params.set("min_area", fmt::format("{}", segmenter.min_area));
    params.set("input_borders", segmenter.input_resolution_borders ? "1" : "0");
    return params;
  }
};

class SegmentObfuscator : public Obfuscator {
 public:
  SegmentObfuscator(ObfuscationScheme resolved, SegmentOptions options, const std::filesystem::path& models_dir)
      : Obfuscator(std::move(resolved)), options_(std::move(options)) {
    if (options_.text_filter) text_ = std::make_unique<TextDetector>(models_dir);
  }

  ObfuscatedImage apply(const cv::Mat& input, const ObfuscationContext& context) const override {
    const cv::Mat image = to_bgr(input);
    const int thickness = options_.thickness > 0 ? options_.thickness : default_border_thickness(image.size());
    ObfuscatedImage result;
    result.labels = segment_image(image, options_.segmenter);
    if (text_) {
      result.mask = fill_text_regions(result.labels, text_->detect(image), text_filter_margin(image.size()));
      result.labels = relabel_connected(result.labels);
    }
    if (options_.render == "borders") {
      result.image = render_borders(result.labels, thickness);
      result.two_valued = true;
    } else {
      result.image = render_random_colours(result.labels, image_seed(context.seed, context.image_name));
    }
    return result;
  }

 private:
  SegmentOptions options_;
  std::unique_ptr<TextDetector> text_;
};

}  // namespace

MethodDefinition segment_method() {
  const SegmenterOptions fine = SegmenterOptions::preset(Granularity::fine);
  const SegmenterOptions coarse = SegmenterOptions::preset(Granularity::coarse);
  MethodDefinition method;
  method.info = {
      "segment",
      "Whole-image segmentation without semantics (classical stand-in for SAM): watershed "
      "superpixels of the CIELAB gradient merged hierarchically, at a working resolution fixed "
      "relative to the image. Rendered as random-colour masks or black borders on white.",
      PrivacyLevel::whole_image,
      {{"granularity", "fine", "coarse | fine (SAM 16x16 vs 32x32 grid in the paper)"},
       {"render", "borders", "masks (random colour per segment) | borders (outlines, two-valued)"},
       {"thickness", "0", "border width in px; 0: 1 px per 1000 px of the long side"},
       {"text-filter", "0", "1: detect text (PP-OCRv4) and make each text region part of one segment"},
       {"working_size", std::to_string(fine.working_size), "long side the segmentation runs at, px"},
       {"threshold", fmt::format("{}", fine.merge_threshold),
        fmt::format("merge cost limit, CIELAB units: higher gives fewer segments (coarse: {})", coarse.merge_threshold)},
       {"min_area", fmt::format("{}", fine.min_area),
        fmt::format("smallest segment, fraction of the image (coarse: {})", coarse.min_area)},
       {"input_borders", fine.input_resolution_borders ? "1" : "0",
        "1: borders placed again on the input image's own gradient; 0: on the working grid (maps built before this "
        "parameter existed)",
        false, "0"}},
      {TextDetector::kModelFile},
      {"masks use --seed (mixed with the image name) for colours; borders do not depend on it"}};
  method.resolve = [](const Params& given) { return SegmentOptions::from_params(given).to_params(); };
  method.create = [](const ObfuscationScheme& resolved, const std::filesystem::path& models_dir) {
    return std::make_unique<SegmentObfuscator>(resolved, SegmentOptions::from_params(resolved.params), models_dir);
  };
  return method;
}

}  // namespace obscura
