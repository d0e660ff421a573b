#include "obscura/privacy/privacy_report.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "obscura/eval/report.h"
#include "obscura/io/image_codec.h"
#include "obscura/io/image_files.h"
#include "obscura/obfuscation/label_directory.h"
#include "obscura/obfuscation/methods/method.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/privacy/image_quality.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/base64.h"
#include "obscura/util/error.h"
#include "obscura/util/parallel.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

// The scheme without parameters that only say where data live (label folders), so the
// name shows how images were obfuscated and stays the same wherever the data are.
std::string display_name(const ObfuscationScheme& given) {
  ObfuscationScheme shown = given;
  for (const MethodInfo& method : list_methods()) {
    if (method.name != given.method) continue;
    std::map<std::string, std::string> values = given.params.values();
    for (const ParamInfo& param : method.params) {
      if (param.data_location) values.erase(param.name);
    }
    shown.params = Params(values);
  }
  return shown.to_string();
}

cv::Mat downscaled(const cv::Mat& image, int max_side) {
  const int side = std::max(image.cols, image.rows);
  if (max_side <= 0 || side <= max_side) return image;
  const double scale = static_cast<double>(max_side) / side;
  cv::Mat small;
  cv::resize(image, small, cv::Size(std::max(1, static_cast<int>(std::lround(image.cols * scale))),
                                    std::max(1, static_cast<int>(std::lround(image.rows * scale)))),
             0, 0, cv::INTER_AREA);
  return small;
}

bool reads_generated_labels(const ObfuscationScheme& resolved, const fs::path& dir) {
  return !dir.empty() && resolved.method == "labels" &&
         fs::path(resolved.params.get_string("dir", "")).lexically_normal() == dir.lexically_normal();
}

nlohmann::json finite_or_null(double value) { return std::isfinite(value) ? nlohmann::json(value) : nullptr; }

nlohmann::json text_json(const TextLeakage& t) {
  const auto fraction = [](int n, int of) { return of ? nlohmann::json(static_cast<double>(n) / of) : nullptr; };
  return {{"rendered", t.rendered},
          {"exact", t.exact},
          {"within_one", t.within_one},
          {"exact_fraction", t.exact_fraction()},
          {"within_one_fraction", t.within_one_fraction()},
          {"sign", {{"rendered", t.rendered - t.surface_rendered},
                    {"exact", t.exact - t.surface_exact},
                    {"within_one", t.within_one - t.surface_within_one},
                    {"exact_fraction", fraction(t.exact - t.surface_exact, t.rendered - t.surface_rendered)}}},
          {"surface", {{"rendered", t.surface_rendered},
                       {"exact", t.surface_exact},
                       {"within_one", t.surface_within_one},
                       {"exact_fraction", fraction(t.surface_exact, t.surface_rendered)}}}};
}

nlohmann::json measurement_json(const PrivacyMeasurement& m, bool calibrated) {
  nlohmann::json objects = nlohmann::json::object();
  for (const auto& [category, leakage] : m.objects) {
    objects[category] = {{"original", leakage.original},
                         {"recalled", leakage.recalled},
                         {"obfuscated", leakage.obfuscated},
                         {"recall", leakage.original ? nlohmann::json(leakage.recall()) : nullptr}};
  }
  nlohmann::json result = {
          {"text", text_json(m.text)},
          {"objects", objects},
          {"inversion",
           {{"attack", m.attack},
            {"psnr_output", finite_or_null(m.psnr_output)},
            {"ssim_output", m.ssim_output},
            {"psnr_attack", finite_or_null(m.psnr_attack)},
            {"ssim_attack", m.ssim_attack}}},
          {"bits_per_pixel", m.bits_per_pixel}};
  if (calibrated) result["text_calibrated"] = text_json(m.text_calibrated);
  return result;
}

// The image shown at `scale`, JPEG-encoded for the page.
std::string example_jpeg(const cv::Mat& image, double scale) {
  cv::Mat shown;
  cv::resize(image, shown, cv::Size(), scale, scale, cv::INTER_AREA);
  return encode_image(to_bgr(shown), ImageFormat::jpg);
}

}  // namespace

void PrivacyReportOptions::check() const {
  words.check();
  ocr.check();
  inversion.check();
  if (!(min_iou > 0 && min_iou <= 1)) fail("privacy report: min_iou {} must be in (0, 1]", min_iou);
  if (max_side < 0 || (max_side > 0 && max_side < 64)) fail("privacy report: max_side {} must be 0 or >= 64", max_side);
  if (jobs < 1) fail("privacy report: jobs {} must be >= 1", jobs);
  if (calibrated_attacker) attacker.check();
  if (example_images < 0) fail("privacy report: example_images {} must be >= 0", example_images);
  if (example_side < 64 || example_side > 4096) fail("privacy report: example_side {} must be 64..4096", example_side);
  if (schemes.empty()) fail("privacy report: no schemes to measure");
}

std::vector<PrivacyInput> list_privacy_inputs(const fs::path& dir, int max_images) {
  if (max_images < 0) fail("max_images must be >= 0, got {}", max_images);
  if (!fs::is_directory(dir)) fail("images: {} is not a folder", dir.string());
  std::vector<PrivacyInput> inputs;
  for (ImageFile& file : list_image_files(dir, ImageFileKind::kPhoto)) {
    inputs.push_back({std::move(file.path), std::move(file.name)});
  }
  if (inputs.empty()) fail("images: {} holds no images (.jpg, .png, .tif, .bmp, .webp)", dir.string());
  if (max_images > 0 && inputs.size() > static_cast<size_t>(max_images)) inputs.resize(max_images);
  return inputs;
}

std::vector<ObfuscationScheme> default_privacy_schemes(const fs::path& labels_dir) {
  const std::string dir = labels_dir.string();
  std::vector<ObfuscationScheme> schemes;
  for (const char* text : {"original", "blur(ksize=41)", "blur(ksize=81)", "pixelize(factor=10)", "pixelize(factor=20)",
                           "canny", "edges-ldc", "segment(granularity=coarse,render=masks)",
                           "segment(granularity=coarse,render=borders)", "segment(granularity=fine,render=masks)",
                           "segment(granularity=fine,render=borders)",
                           "segment(granularity=fine,render=masks,text-filter=1)",
                           "segment(granularity=fine,render=borders,text-filter=1)", "anonymize",
                           "anonymize(fill=inpaint,shape=refined)"}) {
    schemes.push_back(ObfuscationScheme::parse(text));
  }
  for (const char* render : {"semantic", "borders"}) {
    for (const char* filter : {"0", "1"}) {
      ObfuscationScheme labels{"labels", {}};
      labels.params.set("dir", dir);
      labels.params.set("render", render);
      labels.params.set("text-filter", filter);
      schemes.push_back(labels);
    }
  }
  return schemes;
}

PrivacyMeasurement PrivacyReport::total(size_t scheme) const {
  PrivacyMeasurement sum;
  if (measurements.empty()) return sum;
  for (const auto& per_image : measurements) {
    const PrivacyMeasurement& m = per_image.at(scheme);
    sum.text += m.text;
    sum.text_calibrated += m.text_calibrated;
    for (const auto& [category, leakage] : m.objects) sum.objects[category] += leakage;
    sum.attack = m.attack;
    sum.psnr_output += m.psnr_output;
    sum.ssim_output += m.ssim_output;
    sum.psnr_attack += m.psnr_attack;
    sum.ssim_attack += m.ssim_attack;
    sum.bits_per_pixel += m.bits_per_pixel;
  }
  const double n = static_cast<double>(measurements.size());
  sum.psnr_output /= n;
  sum.ssim_output /= n;
  sum.psnr_attack /= n;
  sum.ssim_attack /= n;
  sum.bits_per_pixel /= n;
  return sum;
}

nlohmann::json PrivacyReport::to_json() const {
  nlohmann::json methods = nlohmann::json::array();
  for (size_t s = 0; s < schemes.size(); ++s) {
    const bool calibrated = settings.value("calibrated_attacker", false);
    nlohmann::json method = measurement_json(total(s), calibrated);
    method["name"] = names[s];
    method["scheme"] = schemes[s].to_json();
    nlohmann::json per_image = nlohmann::json::array();
    for (size_t i = 0; i < images.size(); ++i) {
      nlohmann::json entry = measurement_json(measurements[i][s], calibrated);
      entry["image"] = images[i];
      per_image.push_back(entry);
    }
    method["per_image"] = per_image;
    methods.push_back(method);
  }
  return {{"obscura_version", OBSCURA_VERSION}, {"settings", settings}, {"images", images}, {"methods", methods}};
}

std::vector<FrontierPoint> PrivacyReport::frontier() const { return frontier_points(to_json(), recall); }

PrivacyReport measure_privacy(const std::vector<PrivacyInput>& inputs, const PrivacyReportOptions& options,
                              const std::function<void(size_t, size_t)>& progress) {
  options.check();
  if (inputs.empty()) fail("privacy report: no images given");
  PrivacyReport report;
  for (const PrivacyInput& input : inputs) {
    // Names key the label maps written under generated_labels_dir: they must stay inside.
    const fs::path name(input.name);
    if (input.name.empty() || name.is_absolute() || std::find(name.begin(), name.end(), "..") != name.end()) {
      fail("privacy report: image name '{}' of {} must be a relative path without '..'", input.name,
           input.path.string());
    }
    report.images.push_back(input.name);
  }
  bool generates_labels = false;
  for (const ObfuscationScheme& given : options.schemes) {
    report.names.push_back(display_name(given));
    report.schemes.push_back(resolve_scheme(given));
    generates_labels = generates_labels || reads_generated_labels(report.schemes.back(), options.generated_labels_dir);
  }
  // The label folder must exist before a labels obfuscator is made.
  if (generates_labels) fs::create_directories(options.generated_labels_dir);
  std::vector<std::unique_ptr<Obfuscator>> obfuscators;
  for (const ObfuscationScheme& scheme : report.schemes) obfuscators.push_back(make_obfuscator(scheme, options.models_dir));
  const std::unique_ptr<Obfuscator> label_source =
      generates_labels ? make_obfuscator(ObfuscationScheme::parse("segment(granularity=fine,render=masks)"), options.models_dir)
                       : nullptr;
  const TextRecognizer ocr(options.ocr);
  const std::unique_ptr<TextAttacker> attacker =
      options.calibrated_attacker ? std::make_unique<TextAttacker>(options.models_dir, options.ocr, options.attacker)
                                  : nullptr;
  const PrivateObjectDetector detector(options.models_dir);
  const size_t example_count = std::min(inputs.size(), static_cast<size_t>(options.example_images));
  report.examples.resize(example_count);

  report.measurements.assign(inputs.size(), std::vector<PrivacyMeasurement>(report.schemes.size()));
  std::mutex progress_mutex;
  size_t done = 0;
  const size_t total = inputs.size() * report.schemes.size();

  parallel_for(inputs.size(), options.jobs, [&](size_t i) {
    const PrivacyInput& input = inputs[i];
    try {
      const ObfuscationContext context{options.models_dir, options.seed, input.name};
      const cv::Mat image = downscaled(to_bgr(read_image(input.path)), options.max_side);
      const RenderedText worded = render_words(image, options.words, image_seed(options.seed, input.name));
      if (label_source) {
        const ObfuscatedImage segments = label_source->apply(worded.image, context);
        fs::path target = options.generated_labels_dir / input.name;
        write_label_png(target.replace_extension(".png"), segments.labels);
      }
      const std::vector<Detection> original_objects = detector.detect(worded.image);
      PrivacyExample* example = i < example_count ? &report.examples[i] : nullptr;
      if (example) {
        example->image = input.name;
        example->scale = std::min(1.0, static_cast<double>(options.example_side) / std::max(image.cols, image.rows));
        example->worded_jpeg = example_jpeg(worded.image, example->scale);
        example->words = worded.words;
      }
      for (size_t s = 0; s < report.schemes.size(); ++s) {
        const ObfuscatedImage obfuscated = obfuscators[s]->apply(worded.image, context);
        const std::string bytes = encode_image(obfuscated.image, auto_image_format(obfuscated));
        const cv::Mat received = decode_image(bytes, {}, input.name);
        PrivacyMeasurement& m = report.measurements[i][s];
        m.bits_per_pixel = 8.0 * bytes.size() / (static_cast<double>(received.cols) * received.rows);
        m.text = measure_text_leakage(worded.words, ocr.read(received));
        if (attacker) {
          const std::vector<AttackerRead> reads = attacker->read(received);
          std::vector<RecognizedWord> words;
          for (const AttackerRead& read : reads) words.push_back(read.word);
          m.text_calibrated = measure_text_leakage(worded.words, words);
          if (example) {
            example->received_jpeg.push_back(example_jpeg(received, example->scale));
            example->reads.push_back(reads);
            example->leakage.push_back(m.text_calibrated);
          }
        }
        m.objects = measure_object_leakage(original_objects, detector.detect(received), options.min_iou);
        const Reconstruction reconstruction = invert_obfuscation(report.schemes[s], received, options.inversion);
        m.attack = reconstruction.attack;
        m.psnr_output = psnr(received, worded.image);
        m.ssim_output = ssim(received, worded.image);
        m.psnr_attack = psnr(reconstruction.image, worded.image);
        m.ssim_attack = ssim(reconstruction.image, worded.image);
        if (progress) {
          std::lock_guard lock(progress_mutex);
          progress(++done, total);
        }
      }
    } catch (const Error& e) {
      fail("{}: {}", input.path.string(), e.what());
    } catch (const cv::Exception& e) {
      fail("{}: OpenCV error: {}", input.path.string(), e.err);
    }
  });

  report.recall = options.recall;
  report.settings = {{"seed", options.seed},
                     {"calibrated_attacker", options.calibrated_attacker},
                     {"max_side", options.max_side},
                     {"min_iou", options.min_iou},
                     {"words",
                      {{"per_image", options.words.words},
                       {"min_height", options.words.min_height},
                       {"max_height", options.words.max_height},
                       {"vocabulary_size", options.words.vocabulary.size()},
                       {"surface_fraction", options.words.surface_fraction},
                       {"max_foreshortening", options.words.max_foreshortening},
                       {"max_slope", options.words.max_slope},
                       {"max_shear", options.words.max_shear},
                       {"max_surface_deviation", options.words.max_surface_deviation},
                       {"min_contrast", options.words.min_contrast},
                       {"min_local_contrast", options.words.min_local_contrast}}},
                     {"ocr", {{"engine", "tesseract"}, {"language", options.ocr.language}, {"upscale", options.ocr.upscale}}},
                     {"attacker",
                      {{"line_heights", options.attacker.line_heights},
                       {"page_modes", options.attacker.page_modes},
                       {"max_lines", options.attacker.max_lines},
                       {"agreeing_reads", options.attacker.agreeing_reads},
                       {"agreement_confidence", options.attacker.agreement_confidence},
                       {"shears", options.attacker.shears},
                       {"detection_scale", options.attacker.detection_scale},
                       {"detector_max_side", options.attacker.detector.max_side},
                       {"renderings", options.attacker.renderings},
                       {"whole_image", options.attacker.whole_image}}},
                     {"wiener_noise_to_signal", options.inversion.noise_to_signal}};
  nlohmann::json fonts = nlohmann::json::array();
  for (const fs::path& font : options.words.fonts) fonts.push_back(font.filename().string());
  report.settings["words"]["fonts"] = fonts;
  return report;
}

void write_privacy_report(const PrivacyReport& report, const fs::path& dir) {
  fs::create_directories(dir);
  write_file_atomic(dir / "privacy.json", report.to_json().dump(2) + "\n");
  write_file_atomic(dir / "privacy.html", report.to_html());
  const std::vector<FrontierPoint> points = report.frontier();
  if (!points.empty()) write_file_atomic(dir / "frontier.svg", frontier_svg(points));
}

}  // namespace obscura
