// obscura obfuscate: every obfuscation scheme of the paper over a batch of images.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <thread>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "commands.h"
#include "obscura/io/image_files.h"
#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/batch_obfuscation.h"
#include "obscura/obfuscation/border_repeatability.h"
#include "obscura/obfuscation/contact_sheet.h"
#include "obscura/obfuscation/label_rendering.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/resources.h"
#include "obscura/util/stopwatch.h"
#include "progress.h"

namespace obscura::cli {
namespace {

namespace fs = std::filesystem;

struct ObfuscateOptions {
  std::string method;
  std::vector<std::string> settings;
  std::vector<std::string> inputs;
  std::string out;
  std::string format = "auto";
  int jpeg_quality = 95;
  uint64_t seed = 0;
  int jobs = 0;
  std::string labels_out;
  bool list = false;
  bool json = false;
  std::string contact_sheet;
  bool repeatability = false;
};

std::vector<ImageFile> collect_inputs(const std::vector<std::string>& inputs) {
  return collect_image_files({inputs.begin(), inputs.end()}, ImageFileKind::kAny);
}

void print_methods(bool json) {
  const std::vector<MethodInfo> methods = list_methods();
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const MethodInfo& method : methods) {
      nlohmann::json params = nlohmann::json::array();
      for (const ParamInfo& param : method.params) {
        params.push_back({{"name", param.name}, {"default", param.default_value}, {"description", param.description}});
      }
      out.push_back({{"name", method.name},
                     {"description", method.description},
                     {"privacy", std::string(privacy_level_name(method.privacy))},
                     {"params", params},
                     {"models", method.models},
                     {"notes", method.notes}});
    }
    std::printf("%s\n", out.dump(2).c_str());
    return;
  }
  for (const MethodInfo& method : methods) {
    std::printf("%s  [privacy: %s]\n  %s\n", method.name.c_str(), std::string(privacy_level_name(method.privacy)).c_str(),
                method.description.c_str());
    for (const ParamInfo& param : method.params) {
      std::printf("    %-14s default %-10s %s\n", param.name.c_str(),
                  param.default_value.empty() ? "(none)" : param.default_value.c_str(), param.description.c_str());
    }
    if (!method.models.empty()) {
      std::string models;
      for (const std::string& model : method.models) models += (models.empty() ? "" : ", ") + model;
      std::printf("    models: %s\n", models.c_str());
    }
    for (const std::string& note : method.notes) std::printf("    note: %s\n", note.c_str());
    std::printf("\n");
  }
}

void run_batch(const ObfuscateOptions& options, const GlobalOptions& global) {
  if (options.out.empty()) fail("--out DIR is required");
  if (options.inputs.empty()) fail("no input images given");
  if (options.jobs < 0) fail("--jobs must be >= 0");
  FolderOutputOptions output;
  output.out_dir = options.out;
  output.format = options.format;
  output.encode.jpeg_quality = options.jpeg_quality;
  output.labels_dir = options.labels_out;
  const std::vector<ImageFile> images = collect_inputs(options.inputs);
  if (images.empty()) fail("no images found in the inputs");
  check_folder_outputs(images, output);
  BatchObfuscationOptions batch;
  batch.models_dir = models_dir(global.models_dir);
  batch.seed = options.seed;
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  batch.jobs = static_cast<int>(std::min<size_t>(options.jobs > 0 ? options.jobs : cores, images.size()));
  const std::unique_ptr<Obfuscator> obfuscator =
      make_obfuscator({options.method, Params::parse(options.settings)}, batch.models_dir);

  Progress progress("obfuscate", images.size(), global.quiet);
  const Stopwatch stopwatch;
  const std::vector<WrittenImage> written_images =
      obfuscate_to_folder(*obfuscator, images, output, batch, [&](size_t done, size_t) { progress.update(done); });
  progress.finish();
  const double seconds = stopwatch.total_seconds();

  size_t written = 0, total_bytes = 0, with_hidden = 0;
  double hidden_sum = 0, hidden_largest = 0;
  std::map<std::string, size_t> formats;
  nlohmann::json failures = nlohmann::json::array();
  for (size_t i = 0; i < images.size(); ++i) {
    if (written_images[i].error.empty()) {
      ++written;
      total_bytes += written_images[i].bytes;
      ++formats[std::string(image_format_name(written_images[i].format))];
      const double hidden = written_images[i].hidden_share;
      with_hidden += hidden > 0;
      hidden_sum += hidden;
      hidden_largest = std::max(hidden_largest, hidden);
    } else {
      failures.push_back({{"input", images[i].path.string()}, {"error", written_images[i].error}});
    }
  }
  nlohmann::json summary = {{"scheme", obfuscator->scheme().to_string()},
                            {"out", options.out},
                            {"images", images.size()},
                            {"written", written},
                            {"failed", failures},
                            {"formats", formats},
                            {"mean_bytes", written ? static_cast<double>(total_bytes) / written : 0.0},
                            // What the method removed on purpose (the text filter's text
                            // regions, anonymize's regions), as shares of the image.
                            {"hidden",
                             {{"images", with_hidden},
                              {"mean_share", written ? hidden_sum / written : 0.0},
                              {"largest_share", hidden_largest}}},
                            {"seconds", seconds},
                            {"jobs", batch.jobs}};
  std::printf("%s\n", summary.dump(2).c_str());
  if (!global.quiet) {
    std::fprintf(stderr, "obfuscate: %zu of %zu images written to %s, mean %.1f kB per image\n", written,
                 images.size(), options.out.c_str(), written ? total_bytes / 1000.0 / written : 0.0);
    if (with_hidden > 0) {
      std::fprintf(stderr, "obfuscate: content hidden in %zu of %zu images, %.1f %% of an image on average, %.1f %% at most\n",
                   with_hidden, written, 100.0 * hidden_sum / written, 100.0 * hidden_largest);
    }
  }
  if (!failures.empty()) {
    for (const auto& failure : failures) {
      std::fprintf(stderr, "  failed: %s\n", failure["error"].get<std::string>().c_str());
    }
    fail("{} of {} images failed (listed above)", failures.size(), images.size());
  }
}

// The border map an obfuscation gives for repeatability scoring: the image itself when it
// is two-valued, otherwise the outlines of its segments.
cv::Mat borders_of(const ObfuscatedImage& result, const std::string& scheme) {
  if (result.two_valued) return result.image;
  if (!result.labels.empty()) return render_borders(result.labels, 1);
  fail("--repeatability needs a method with two-valued output or segments; {} has neither", scheme);
}

void run_repeatability(const ObfuscateOptions& options, const GlobalOptions& global) {
  const ObfuscationScheme scheme{options.method, Params::parse(options.settings)};
  const fs::path models = models_dir(global.models_dir);
  const std::unique_ptr<Obfuscator> obfuscator = make_obfuscator(scheme, models);
  const std::vector<ImageFile> images = collect_inputs(options.inputs);
  if (images.size() < 2) fail("--repeatability needs at least two images (consecutive ones are paired)");
  RepeatabilityOptions repeatability;
  repeatability.seed = options.seed;
  nlohmann::json pairs = nlohmann::json::array();
  double score_sum = 0, chance_sum = 0;
  int scored = 0;
  Progress progress("repeatability", images.size() - 1, global.quiet);
  cv::Mat previous = read_image(images[0].path);
  cv::Mat previous_borders = borders_of(obfuscator->apply(previous, {models, options.seed, images[0].name}),
                                        obfuscator->scheme().to_string());
  for (size_t i = 1; i < images.size(); ++i) {
    const cv::Mat current = read_image(images[i].path);
    const cv::Mat current_borders = borders_of(obfuscator->apply(current, {models, options.seed, images[i].name}),
                                               obfuscator->scheme().to_string());
    const auto correspondences = local_correspondences(previous, current, repeatability);
    const RepeatabilityResult result = border_repeatability(correspondences, previous_borders, current_borders, repeatability);
    pairs.push_back({{"a", images[i - 1].name},
                     {"b", images[i].name},
                     {"correspondences", result.correspondences},
                     {"evaluated", result.evaluated},
                     {"score", result.score},
                     {"chance", result.chance}});
    if (result.evaluated > 0) {
      score_sum += result.score;
      chance_sum += result.chance;
      ++scored;
    }
    previous = current;
    previous_borders = current_borders;
    progress.update(i);
  }
  progress.finish();
  const double mean_score = scored ? score_sum / scored : 0.0;
  const double mean_chance = scored ? chance_sum / scored : 0.0;
  const nlohmann::json summary = {{"scheme", obfuscator->scheme().to_string()},
                                  {"pairs", pairs},
                                  {"mean_score", mean_score},
                                  {"mean_chance", mean_chance},
                                  // Cohen-style chance correction: 0 at chance, 1 perfect.
                                  {"kappa", mean_chance < 1 ? (mean_score - mean_chance) / (1 - mean_chance) : 0.0},
                                  {"window", repeatability.window},
                                  {"tolerance", repeatability.tolerance}};
  std::printf("%s\n", summary.dump(2).c_str());
}

// One Lund image (or any) through every method, tiled into one JPEG under a size budget.
void run_contact_sheet(const ObfuscateOptions& options, const GlobalOptions& global) {
  if (options.inputs.size() != 1) fail("--contact-sheet takes exactly one input image");
  const fs::path input(options.inputs[0]);
  const cv::Mat image = read_image(input);
  const fs::path models = models_dir(global.models_dir);
  Progress progress("contact sheet", kMethodContactSheetTiles, global.quiet);
  constexpr size_t kBudget = 300'000;
  const MethodContactSheet sheet =
      make_method_contact_sheet(image, input.filename().string(), models, options.seed, kBudget,
                                [&](size_t done, size_t) { progress.update(done); });
  progress.finish();
  write_file_atomic(options.contact_sheet, sheet.jpeg);
  const nlohmann::json summary = {{"contact_sheet", options.contact_sheet},
                                  {"bytes", sheet.jpeg.size()},
                                  {"jpeg_quality", sheet.jpeg_quality},
                                  {"tiles", sheet.tiles},
                                  {"size", {sheet.size.width, sheet.size.height}}};
  std::printf("%s\n", summary.dump(2).c_str());
}

}  // namespace

void add_obfuscate_command(CLI::App& app, const GlobalOptions& global) {
  auto options = std::make_shared<ObfuscateOptions>();
  CLI::App* command = app.add_subcommand(
      "obfuscate",
      "Obfuscate images with one of the paper's schemes (query and reference images alike).\n"
      "Outputs keep their relative names under --out; DIR/obfuscation.json records the scheme.\n"
      "Prints a JSON summary (images, failures, mean bytes per image, the share of each image the\n"
      "method hid on purpose: text regions, anonymized regions) on stdout. A failed image\n"
      "does not stop the batch; the exit code is 1 when any failed.");
  command->add_option("-m,--method", options->method, "Obfuscation method (see --list)");
  command->add_option("--set", options->settings, "Method parameter key=value (repeatable)")->allow_extra_args(false);
  command->add_option("inputs", options->inputs, "Image files or folders (searched recursively)");
  command->add_option("-o,--out", options->out, "Output folder");
  command->add_option("--format", options->format,
                      "auto | jpg | png | bilevel-png | pbm-zst (auto: bilevel-png for two-valued outputs, png for "
                      "segment colours, jpg otherwise)")
      ->capture_default_str();
  command->add_option("--jpeg-quality", options->jpeg_quality, "JPEG quality 1..100")->capture_default_str();
  command->add_option("--seed", options->seed, "Seed for random segment colours and GrabCut")->capture_default_str();
  command->add_option("-j,--jobs", options->jobs, "Images processed in parallel (0: one per core)")
      ->capture_default_str();
  command->add_option("--labels-out", options->labels_out,
                      "Also write segment ids (16-bit PNG) of segment / labels methods to this folder");
  command->add_flag("--list", options->list, "List every method with its parameters, defaults and privacy level");
  command->add_flag("--json", options->json, "With --list: print JSON");
  command->add_option("--contact-sheet", options->contact_sheet,
                      "Write one JPEG (< 300 kB) showing INPUT through every method, then exit");
  command->add_flag("--repeatability", options->repeatability,
                    "Score how repeatable the method's borders are between consecutive inputs (views of one "
                    "scene); prints JSON");
  command->callback([options, &global] {
    if (options->list) {
      print_methods(options->json);
      return;
    }
    if (!options->contact_sheet.empty()) {
      run_contact_sheet(*options, global);
      return;
    }
    if (options->method.empty()) fail("--method is required (see obscura obfuscate --list)");
    if (options->repeatability) {
      run_repeatability(*options, global);
      return;
    }
    run_batch(*options, global);
  });
}

}  // namespace obscura::cli
