#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "obscura/obfuscation/scheme.h"
#include "obscura/privacy/inversion_attack.h"
#include "obscura/privacy/object_leakage.h"
#include "obscura/privacy/frontier_chart.h"
#include "obscura/privacy/ocr.h"
#include "obscura/privacy/text_attacker.h"
#include "obscura/privacy/text_leakage.h"
#include "obscura/privacy/word_rendering.h"

namespace obscura {

struct PrivacyReportOptions {
  // The schemes measured, as given (resolved internally); see default_privacy_schemes().
  std::vector<ObfuscationScheme> schemes;
  WordRenderingOptions words;
  OcrOptions ocr;
  // The calibrated attacker (text_attacker.h) reads every received image besides the
  // old one (Tesseract's sparse reading of the whole image); off: only the old one.
  bool calibrated_attacker = true;
  TextAttackerOptions attacker;
  InversionOptions inversion;
  double min_iou = 0.5;  // box overlap for an object to count as found again
  int max_side = 1024;   // larger images are downscaled to this long side first (0: never)
  uint64_t seed = 0;     // word placement and obfuscation seeds (mixed with image names)
  int jobs = 1;          // images measured in parallel
  std::filesystem::path models_dir;
  // `labels` schemes need label maps made elsewhere. Those whose dir is this folder get
  // them here: the fine segmentation of each image with its words drawn, written as
  // DIR/NAME.png, standing in for a semantic segmenter's output. Empty: none made.
  std::filesystem::path generated_labels_dir;
  // The first this many images are kept as examples for the HTML page: the image with
  // its words and every scheme's output with what the calibrated attacker read, shown
  // at `example_side` pixels on the long side.
  int example_images = 3;
  int example_side = 480;
  // Localization recall per scheme display name, for the privacy-utility chart
  // (frontier_chart.h); empty: no chart.
  std::map<std::string, SchemeRecall> recall;
  void check() const;
};

// Every method of obfuscation/scheme.h at the paper's settings, with and without the text
// filter where the method has one; `labels` schemes read `labels_dir`.
std::vector<ObfuscationScheme> default_privacy_schemes(const std::filesystem::path& labels_dir);

struct PrivacyInput {
  std::filesystem::path path;
  std::string name;  // relative name: seeds and label maps are keyed by it
};

// The folder's photos, recursively, sorted by their relative names; only the first
// `max_images` (0: all). Throws when `dir` is not a folder or holds no photos.
std::vector<PrivacyInput> list_privacy_inputs(const std::filesystem::path& dir, int max_images = 0);

// One scheme on one image.
struct PrivacyMeasurement {
  TextLeakage text;             // the old attacker: Tesseract's sparse reading
  TextLeakage text_calibrated;  // the calibrated attacker (zero when it is off)
  ObjectLeakage objects;
  std::string attack;         // see Reconstruction::attack
  double psnr_output = 0;     // the obfuscated image against the input, dB
  double ssim_output = 0;
  double psnr_attack = 0;     // the attacker's reconstruction against the input
  double ssim_attack = 0;
  double bits_per_pixel = 0;  // size as `obscura obfuscate` stores it by default
};

// One image shown on the HTML page.
struct PrivacyExample {
  std::string image;
  double scale = 1;                  // shown pixels per measured pixel
  std::string worded_jpeg;           // the image with its words, as shown
  std::vector<RenderedWord> words;   // measured pixels
  std::vector<std::string> received_jpeg;          // [scheme], as shown
  std::vector<std::vector<AttackerRead>> reads;    // [scheme], the calibrated attacker's, measured pixels
  std::vector<TextLeakage> leakage;                // [scheme], calibrated
};

struct PrivacyReport {
  std::vector<std::string> names;               // display names, data locations left out
  std::vector<ObfuscationScheme> schemes;       // resolved
  std::vector<std::string> images;
  std::vector<std::vector<PrivacyMeasurement>> measurements;  // [image][scheme]
  std::vector<PrivacyExample> examples;
  std::map<std::string, SchemeRecall> recall;  // by display name, for the chart
  nlohmann::json settings;

  // Over all images: counts summed, image qualities and sizes averaged.
  PrivacyMeasurement total(size_t scheme) const;
  nlohmann::json to_json() const;
  // The privacy-utility chart's points: schemes with a recall entry.
  std::vector<FrontierPoint> frontier() const;
  // A self-contained page: the summary table, the privacy-utility chart (when recall is
  // known), the examples and the settings.
  std::string to_html() const;
};

// Draws words onto each image (after downscaling), obfuscates it with every scheme,
// stores and decodes it as `obscura obfuscate` would, and measures what an OCR attacker,
// the object and face detectors and an inversion attacker get out of it. `progress`
// (optional) is called with (done, total) image-scheme pairs, from worker threads but
// never concurrently. Throws naming the image on bad input.
PrivacyReport measure_privacy(const std::vector<PrivacyInput>& inputs, const PrivacyReportOptions& options,
                              const std::function<void(size_t, size_t)>& progress = {});

// DIR/privacy.json and DIR/privacy.html (and DIR/frontier.svg when recall is known),
// each written atomically.
void write_privacy_report(const PrivacyReport& report, const std::filesystem::path& dir);

}  // namespace obscura
