// obscura privacy-report: how much each obfuscation leaks to OCR, detectors and inversion.
#include <algorithm>

#include <cstdio>
#include <filesystem>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "commands.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/privacy/frontier_chart.h"
#include "obscura/privacy/privacy_report.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/resources.h"
#include "obscura/util/stopwatch.h"
#include "progress.h"

namespace obscura::cli {
namespace {

namespace fs = std::filesystem;

struct PrivacyArgs {
  std::string images, out, label_maps, recall;
  bool old_attacker_only = false;
  int examples = 3;
  std::vector<std::string> methods;
  uint64_t seed = 0;
  int jobs = 0;
  int max_side = 1024;
  int max_images = 0;
  int words = 12;
};

void run_privacy_report(const PrivacyArgs& args, const GlobalOptions& global) {
  if (args.images.empty()) fail("--images DIR is required");
  if (args.out.empty()) fail("--out DIR is required");
  if (args.jobs < 0) fail("--jobs must be >= 0");
  if (args.max_images < 0) fail("--max-images must be >= 0");
  if (args.examples < 0) fail("--examples must be >= 0");
  const fs::path out(args.out);
  // Label maps for the labels schemes: the user's, or segmentations made under --out.
  const fs::path labels_dir = args.label_maps.empty() ? out / "label-maps" : fs::path(args.label_maps);
  if (!args.label_maps.empty() && !fs::is_directory(labels_dir)) fail("--label-maps {} is not a folder", args.label_maps);

  PrivacyReportOptions options;
  options.models_dir = models_dir(global.models_dir);
  options.seed = args.seed;
  options.max_side = args.max_side;
  options.words.words = args.words;
  options.calibrated_attacker = !args.old_attacker_only;
  options.example_images = args.examples;
  if (!args.recall.empty()) options.recall = read_scheme_recall(args.recall);
  if (args.label_maps.empty()) options.generated_labels_dir = labels_dir;
  if (args.methods.empty()) {
    options.schemes = default_privacy_schemes(labels_dir);
  } else {
    for (const std::string& text : args.methods) {
      ObfuscationScheme scheme = ObfuscationScheme::parse(text);
      if (scheme.method == "labels" && !scheme.params.has("dir")) scheme.params.set("dir", labels_dir.string());
      resolve_scheme(scheme);  // a typo fails now, before any image is read
      options.schemes.push_back(scheme);
    }
  }
  const std::vector<PrivacyInput> inputs = list_privacy_inputs(args.images, args.max_images);
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  options.jobs = static_cast<int>(std::min<size_t>(args.jobs > 0 ? args.jobs : cores, inputs.size()));
  // Parallelism comes from the images; OpenCV's own threads would only compete.
  if (options.jobs > 1) cv::setNumThreads(1);
  options.check();

  Progress progress("privacy", inputs.size() * options.schemes.size(), global.quiet);
  const Stopwatch stopwatch;
  const PrivacyReport report = measure_privacy(inputs, options, [&](size_t done, size_t) { progress.update(done); });
  progress.finish();
  write_privacy_report(report, out);
  const double seconds = stopwatch.total_seconds();

  nlohmann::json methods = nlohmann::json::array();
  for (size_t s = 0; s < report.schemes.size(); ++s) {
    const PrivacyMeasurement m = report.total(s);
    methods.push_back({{"name", report.names[s]},
                       {"words_exact", m.text.exact_fraction()},
                       {"words_within_one", m.text.within_one_fraction()},
                       {"words_exact_calibrated", options.calibrated_attacker ? nlohmann::json(m.text_calibrated.exact_fraction())
                                                                              : nlohmann::json()},
                       {"persons_recalled", m.objects.at("person").recalled},
                       {"persons", m.objects.at("person").original},
                       {"ssim_attack", m.ssim_attack},
                       {"bits_per_pixel", m.bits_per_pixel}});
  }
  const nlohmann::json summary = {{"out", out.string()},
                                  {"images", report.images.size()},
                                  {"words_rendered", report.total(0).text.rendered},
                                  {"methods", methods},
                                  {"seconds", seconds},
                                  {"jobs", options.jobs}};
  std::printf("%s\n", summary.dump(2).c_str());
  if (!global.quiet) {
    std::fprintf(stderr, "privacy-report: %zu images x %zu methods in %.0f s: %s, %s\n", report.images.size(),
                 report.schemes.size(), seconds, (out / "privacy.json").string().c_str(),
                 (out / "privacy.html").string().c_str());
  }
}

struct FrontierArgs {
  std::string privacy, recall, out;
};

void run_privacy_frontier(const FrontierArgs& args, const GlobalOptions& global) {
  nlohmann::json privacy;
  try {
    privacy = nlohmann::json::parse(read_file(args.privacy));
  } catch (const nlohmann::json::exception& e) {
    fail("--privacy {}: not valid JSON: {}", args.privacy, e.what());
  }
  const std::vector<FrontierPoint> points = frontier_points(privacy, read_scheme_recall(args.recall));
  if (points.empty()) fail("--recall {} names none of the schemes in {}", args.recall, args.privacy);
  write_file_atomic(args.out, frontier_svg(points));
  nlohmann::json summary = nlohmann::json::array();
  for (const FrontierPoint& p : points) {
    summary.push_back({{"name", p.scheme},
                       {"words_read", p.words_read},
                       {"objects_found", p.objects_found},
                       {"recall_0.25m_2deg", p.recall.coarse},
                       {"recall_0.05m_1deg", p.recall.fine},
                       {"recall_source", p.recall.source}});
  }
  std::printf("%s\n", summary.dump(2).c_str());
  if (!global.quiet) std::fprintf(stderr, "privacy-frontier: %zu schemes: %s\n", points.size(), args.out.c_str());
}

}  // namespace

void add_privacy_command(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<PrivacyArgs>();
  CLI::App* command = app.add_subcommand(
      "privacy-report",
      "Measure what each obfuscation leaks: known words are drawn onto every image and read back with Tesseract\n"
      "(exact and within one edit), persons / vehicles / screens (NanoDet-m) and faces (YuNet) of the original are\n"
      "looked for in the obfuscated image, and a simple attacker inverts blur (Wiener) and pixelization (bicubic),\n"
      "scored by PSNR / SSIM; bits per pixel are the stored size. Writes DIR/privacy.json and DIR/privacy.html\n"
      "and prints a JSON summary.");
  command->add_option("--images", args->images, "Folder of photos (searched recursively; required)");
  command->add_option("-o,--out", args->out, "Output folder (required)");
  command->add_option("--methods", args->methods,
                      "Schemes to measure, e.g. original 'blur(ksize=41)' 'segment(render=borders,text-filter=1)' "
                      "(default: every method at the paper's settings)");
  command->add_option("--label-maps", args->label_maps,
                      "Label maps for labels schemes (default: the fine segmentation of each image with its words, "
                      "written to OUT/label-maps)");
  command->add_option("--seed", args->seed, "Seed for word placement and obfuscation")->capture_default_str();
  command->add_option("-j,--jobs", args->jobs, "Images measured in parallel (0: one per core)")->capture_default_str();
  command->add_option("--max-side", args->max_side, "Downscale images to this long side first (0: never)")
      ->capture_default_str();
  command->add_option("--max-images", args->max_images, "Measure only the first N images by name (0: all)")
      ->capture_default_str();
  command->add_option("--words", args->words, "Words drawn per image (sizes 16-80 px, half upright on plain ground, "
                      "half warped onto the photo's surfaces)")->capture_default_str();
  command->add_flag("--old-attacker-only", args->old_attacker_only,
                    "Read words only with Tesseract's sparse whole-image reading (fast), not with the calibrated "
                    "attacker (PP-OCRv4 lines, several scales, modes, polarities and renderings)");
  command->add_option("--examples", args->examples, "Images shown with every scheme's output in privacy.html")
      ->capture_default_str();
  command->add_option("--recall", args->recall,
                      "JSON of localization recall per scheme name (see privacy-frontier --help): adds the "
                      "privacy-utility chart to privacy.html and writes OUT/frontier.svg");
  command->callback([args, &global] { run_privacy_report(*args, global); });

  auto frontier = std::make_shared<FrontierArgs>();
  CLI::App* chart = app.add_subcommand(
      "privacy-frontier",
      "Plot the privacy-utility frontier: per scheme, localization recall at (25 cm, 2 deg) and (5 cm, 1 deg) against\n"
      "the words the calibrated attacker read and the objects found again, from a privacy-report's privacy.json\n"
      "and a recall file {\"schemes\": {NAME: {\"metrics\": \"EVAL_OUT/metrics.json\"} or\n"
      "{\"recall\": {\"0.25m_2deg\": R, \"0.05m_1deg\": R}, \"source\": \"...\"}}} (metrics paths relative to the file).\n"
      "Writes one SVG and prints the joined points as JSON.");
  chart->add_option("--privacy", frontier->privacy, "privacy.json written by privacy-report")->required();
  chart->add_option("--recall", frontier->recall, "Recall per scheme name (JSON, see above)")->required();
  chart->add_option("-o,--out", frontier->out, "SVG file to write")->required();
  chart->callback([frontier, &global] { run_privacy_frontier(*frontier, global); });
}

}  // namespace obscura::cli
