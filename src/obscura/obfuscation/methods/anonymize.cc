#include <algorithm>
#include <memory>
#include <set>

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include "obscura/detection/face_detector.h"
#include "obscura/detection/object_detector.h"
#include "obscura/detection/text_detector.h"
#include "obscura/detection/tiled_detection.h"
#include "obscura/obfuscation/ade20k_classes.h"
#include "obscura/obfuscation/label_directory.h"
#include "obscura/obfuscation/methods/method.h"
#include "obscura/util/random.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

// The privacy classes the bundled detectors cover, closest to the paper's list. "train"
// is left out: NanoDet-m reports street facades in perspective as trains (9 of Lund's 29
// photos), which would black out whole houses.
const std::vector<std::string>& default_classes() {
  static const std::vector<std::string> classes = {
      "person", "bicycle", "car", "motorcycle", "bus", "truck", "boat", "airplane",
      "bird", "cat", "dog", "horse", "sheep", "cow", "elephant", "bear", "zebra", "giraffe",
      "tv", "laptop", "cell_phone", "book", "clock", "stop_sign", "traffic_light", "face", "text"};
  return classes;
}

// Paper classes no bundled detector covers: only label maps can mask them.
const std::vector<std::string>& label_only_classes() {
  static const std::vector<std::string> classes = {"painting", "mirror", "poster", "flag", "bulletin_board",
                                                   "signboard", "screen", "crt_screen", "monitor", "computer",
                                                   "van", "ship", "minibike", "animal", "television_receiver"};
  return classes;
}

// Below this share of its box, a GrabCut silhouette is taken as failed.
constexpr double kMinRefinedCover = 0.25;

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) items.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return items;
}

std::string join(const std::vector<std::string>& items) {
  std::string text;
  for (const std::string& item : items) text += (text.empty() ? "" : ",") + item;
  return text;
}

cv::Scalar parse_colour(const std::string& text) {
  const std::vector<std::string> parts = split_list(text);
  if (parts.size() != 3) fail("anonymize: color '{}' must be R,G,B (0..255 each)", text);
  int rgb[3];
  for (int i = 0; i < 3; ++i) {
    try {
      size_t used = 0;
      rgb[i] = std::stoi(parts[i], &used);
      if (used != parts[i].size() || rgb[i] < 0 || rgb[i] > 255) throw std::invalid_argument("range");
    } catch (const std::exception&) {
      fail("anonymize: color '{}' must be R,G,B (0..255 each)", text);
    }
  }
  return cv::Scalar(rgb[2], rgb[1], rgb[0]);
}

struct AnonymizeOptions {
  std::vector<std::string> classes = default_classes();
  std::string fill = "single";
  std::string color = "0,0,0";
  std::string shape = "box";
  std::string labels;  // folder of ADE20K label maps
  int label_base = 0;  // 0: Mask2Former ids (wall = 0); 1: ADE20K annotation PNGs (wall = 1)
  bool detectors = true;
  double object_score = 0.4;
  double face_score = 0.6;
  double margin = 0.005;  // grown on each side, fraction of the image's long side
  int inpaint_radius = 5;
  int tile = 0;  // detector tile side in pixels (0: whole image only)

  static AnonymizeOptions from_params(const Params& params) {
    AnonymizeOptions options;
    const std::string classes = params.get_string("classes", "default");
    if (classes == "default") {
      options.classes = default_classes();
    } else if (classes == "paper") {
      options.classes = paper_privacy_classes();
    } else {
      options.classes = split_list(classes);
    }
    options.fill = params.get_choice("fill", options.fill, {"single", "inpaint"});
    options.color = params.get_string("color", options.color);
    parse_colour(options.color);
    options.shape = params.get_choice("shape", options.shape, {"box", "refined"});
    options.labels = params.get_string("labels", options.labels);
    options.label_base = params.get_int("label_base", options.label_base);
    options.detectors = params.get_bool("detectors", options.detectors);
    options.object_score = params.get_double("object_score", options.object_score);
    options.face_score = params.get_double("face_score", options.face_score);
    options.margin = params.get_double("margin", options.margin);
    options.inpaint_radius = params.get_int("inpaint_radius", options.inpaint_radius);
    options.tile = params.get_int("tile", options.tile);
    params.check_all_used("anonymize");
    options.check();
    return options;
  }

  void check() const {
    if (classes.empty()) fail("anonymize: classes is empty");
    if (label_base != 0 && label_base != 1) fail("anonymize: label_base must be 0 or 1");
    if (!(object_score > 0 && object_score < 1)) fail("anonymize: object_score must be in (0, 1)");
    if (!(face_score > 0 && face_score < 1)) fail("anonymize: face_score must be in (0, 1)");
    if (!(margin >= 0 && margin <= 0.1)) fail("anonymize: margin {} must be 0..0.1", margin);
    if (inpaint_radius < 1 || inpaint_radius > 50) fail("anonymize: inpaint_radius must be 1..50");
    if (tile != 0 && tile < 32) fail("anonymize: tile {} must be 0 (whole image only) or >= 32 pixels", tile);
    for (const std::string& name : classes) {
      const bool detectable = ObjectDetector::class_index(name) >= 0 || name == "face" || name == "text";
      const bool in_labels = ade20k_class_index(name) >= 0;
      if (!detectable && !in_labels) {
        fail("anonymize: unknown class '{}' (expected COCO names such as person or cell_phone, face, text, "
             "or ADE20K names with labels=DIR)",
             name);
      }
      if (labels.empty() && (!detectable || !detectors)) {
        fail("anonymize: class '{}' needs label maps: no bundled detector covers it (set labels=DIR with "
             "ADE20K label maps)",
             name);
      }
    }
    if (!detectors && labels.empty()) fail("anonymize: detectors=0 needs labels=DIR");
  }

  Params to_params() const {
    Params params;
    params.set("classes", join(classes));
    params.set("fill", fill);
    params.set("color", color);
    params.set("shape", shape);
    params.set("labels", labels);
    params.set("label_base", std::to_string(label_base));
    params.set("detectors", detectors ? "1" : "0");
    params.set("object_score", fmt::format("{}", object_score));
    params.set("face_score", fmt::format("{}", face_score));
    params.set("margin", fmt::format("{}", margin));
    params.set("inpaint_radius", std::to_string(inpaint_radius));
    params.set("tile", std::to_string(tile));
    return params;
  }
};

class AnonymizeObfuscator : public Obfuscator {
 public:
  AnonymizeObfuscator(ObfuscationScheme resolved, AnonymizeOptions options, const std::filesystem::path& models_dir)
      : Obfuscator(std::move(resolved)), options_(std::move(options)), colour_(parse_colour(options_.color)) {
    for (const std::string& name : options_.classes) {
      if (options_.detectors) {
        if (const int index = ObjectDetector::class_index(name); index >= 0) object_classes_.insert(index);
        if (name == "face") want_faces_ = true;
        if (name == "text") want_text_ = true;
      }
      if (!options_.labels.empty()) {
        if (const int index = ade20k_class_index(name); index >= 0) label_classes_.insert(index + options_.label_base);
      }
    }
    if (!object_classes_.empty()) {
      ObjectDetectorOptions detector_options;
      detector_options.score_threshold = static_cast<float>(options_.object_score);
      objects_ = std::make_unique<ObjectDetector>(models_dir, detector_options);
    }
    if (want_faces_) {
      FaceDetectorOptions detector_options;
      detector_options.score_threshold = static_cast<float>(options_.face_score);
      faces_ = std::make_unique<FaceDetector>(models_dir, detector_options);
    }
    if (want_text_) text_ = std::make_unique<TextDetector>(models_dir);
    if (!options_.labels.empty()) labels_ = std::make_unique<LabelDirectory>(options_.labels);
  }

  ObfuscatedImage apply(const cv::Mat& input, const ObfuscationContext& context) const override {
    const cv::Mat image = to_bgr(input);
    const int grow = static_cast<int>(std::lround(options_.margin * std::max(image.cols, image.rows)));
    cv::Mat mask(image.size(), CV_8UC1, cv::Scalar(0));
    if (objects_) {
      std::vector<Detection> wanted;
      for (Detection& detection : detect(*objects_, image)) {
        if (object_classes_.count(detection.class_id)) wanted.push_back(std::move(detection));
      }
      if (options_.shape == "refined") {
        refine_objects(image, wanted, image_seed(context.seed, context.image_name), grow, mask);
      } else {
        mask |= detection_mask(wanted, image.size(), grow);
      }
    }
    if (faces_) mask |= detection_mask(detect(*faces_, image), image.size(), grow);
    if (text_) mask |= detection_mask(detect(*text_, image), image.size(), grow);
    if (labels_) {
      const cv::Mat classes = labels_->load(context.image_name, image.size());
      cv::Mat from_labels(image.size(), CV_8UC1, cv::Scalar(0));
      for (int y = 0; y < classes.rows; ++y) {
        uint8_t* out = from_labels.ptr<uint8_t>(y);
        for (int x = 0; x < classes.cols; ++x) {
          const int value = classes.depth() == CV_8U ? classes.at<uint8_t>(y, x) : classes.at<uint16_t>(y, x);
          if (label_classes_.count(value)) out[x] = 255;
        }
      }
      if (grow > 0) {
        cv::dilate(from_labels, from_labels,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
      }
      mask |= from_labels;
    }
    ObfuscatedImage result;
    if (options_.fill == "inpaint" && cv::countNonZero(mask) > 0) {
      cv::inpaint(image, mask, result.image, options_.inpaint_radius, cv::INPAINT_TELEA);
    } else {
      result.image = image.clone();
      result.image.setTo(colour_, mask);
    }
    result.mask = mask;
    return result;
  }

 private:
  template <typename Detector>
  std::vector<Detection> detect(const Detector& detector, const cv::Mat& image) const {
    TilingOptions tiling;
    tiling.tile_size = options_.tile;
    return detect_tiled(image, [&](const cv::Mat& part) { return detector.detect(part); }, tiling);
  }

  // GrabCut inside each box (a little context around it) keeps the object's silhouette
  // instead of the whole box; the box itself bounds the result.
  void refine_objects(const cv::Mat& image, const std::vector<Detection>& objects, uint64_t seed, int grow,
                      cv::Mat& mask) const {
    const cv::Rect bounds(0, 0, image.cols, image.rows);
    for (const Detection& detection : objects) {
      const cv::Rect box = cv::Rect(cvFloor(detection.box.x), cvFloor(detection.box.y),
                                    cvCeil(detection.box.width), cvCeil(detection.box.height)) & bounds;
      if (box.width < 4 || box.height < 4) {
        mask(box).setTo(255);
        continue;
      }
      const int pad = std::max(4, std::max(box.width, box.height) / 10);
      const cv::Rect roi = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) & bounds;
      cv::Mat segmentation, background, foreground;
      // GrabCut draws its initial clustering from OpenCV's thread-local generator. The box's
      // hash wraps in 32 bits and is sign-extended, as the int arithmetic it replaces did
      // (that overflowed, which UBSan reported), so seeded outputs stay as they were.
      const uint32_t box_hash = static_cast<uint32_t>(box.x) * 73856093u ^ static_cast<uint32_t>(box.y) * 19349663u;
      cv::theRNG().state = seed ^ static_cast<uint64_t>(static_cast<int64_t>(static_cast<int32_t>(box_hash)));
      cv::grabCut(image(roi), segmentation, box - roi.tl(), background, foreground, 3, cv::GC_INIT_WITH_RECT);
      cv::Mat object = (segmentation == cv::GC_FGD) | (segmentation == cv::GC_PR_FGD);
      // GrabCut can lose a small or low-contrast object entirely; hiding the whole box
      // is then the only safe answer.
      if (cv::countNonZero(object(box - roi.tl())) < kMinRefinedCover * box.area()) {
        object.setTo(0);
        object(box - roi.tl()).setTo(255);
      }
      if (grow > 0) {
        cv::dilate(object, object, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
      }
      cv::Mat target = mask(roi);
      target |= object;
    }
  }

  AnonymizeOptions options_;
  cv::Scalar colour_;
  std::set<int> object_classes_;
  std::set<int> label_classes_;
  bool want_faces_ = false;
  bool want_text_ = false;
  std::unique_ptr<ObjectDetector> objects_;
  std::unique_ptr<FaceDetector> faces_;
  std::unique_ptr<TextDetector> text_;
  std::unique_ptr<LabelDirectory> labels_;
};

}  // namespace

MethodDefinition anonymize_method() {
  MethodDefinition method;
  method.info = {
      "anonymize",
      "Selective anonymization (the paper's easy-anon): regions of privacy classes found by NanoDet-m "
      "(objects), YuNet (faces), PP-OCRv4 (text) and/or imported ADE20K label maps are filled with one "
      "colour or inpainted (Telea).",
      PrivacyLevel::partial,
      {{"classes", "default", "comma list of COCO names (person, car, cell_phone, ...), face, text, or ADE20K "
                              "names with labels=DIR; 'default': " + join(default_classes()) +
                              "; 'paper': the paper's ADE20K list (needs labels=DIR)"},
       {"fill", "single", "single (solid colour) | inpaint (Telea, from pixels outside the region only)"},
       {"color", "0,0,0", "R,G,B of fill=single"},
       {"shape", "box", "box (whole detection boxes: hides shape too) | refined (GrabCut silhouette in each "
                        "object box, the whole box where GrabCut keeps < 25% of it; faces and text stay boxes)"},
       {"labels", "", "folder of ADE20K label maps (Mask2Former output), matched by image name", true},
       {"label_base", "0", "0: label = ADE20K index (wall = 0, Mask2Former / mmseg); 1: wall = 1 (ADE "
                           "annotation PNGs, 0 = other)"},
       {"detectors", "1", "0: use only the label maps"},
       {"object_score", "0.4", "NanoDet-m score threshold"},
       {"face_score", "0.6", "YuNet score threshold"},
       {"margin", "0.005", "regions grow by this fraction of the image's long side on each side"},
       {"inpaint_radius", "5", "Telea neighbourhood radius, px"},
       {"tile", "0", "detector tile side, px: also run every detector on overlapping tiles of this size, so "
                     "faces and text too small at the detectors' input size (YuNet 640, NanoDet 416) are found "
                     "(0: whole image only; e.g. 1280 for 12 MP photos, ~10x slower)"}},
      {ObjectDetector::kModelFile, FaceDetector::kModelFile, TextDetector::kModelFile},
      {"paper classes without a bundled detector (need labels=DIR): " + join(label_only_classes()),
       "label ids follow ADE20K's 150 classes, e.g. person 12, car 20, painting 22, mirror 27, signboard 43, "
       "poster 100, bulletin_board 144, clock 148, flag 149 (label_base=0)"}};
  method.resolve = [](const Params& given) { return AnonymizeOptions::from_params(given).to_params(); };
  method.create = [](const ObfuscationScheme& resolved, const std::filesystem::path& models_dir) {
    return std::make_unique<AnonymizeObfuscator>(resolved, AnonymizeOptions::from_params(resolved.params),
                                                 models_dir);
  };
  return method;
}

}  // namespace obscura
