// obscura obfuscate: every obfuscation scheme of the paper over a batch of images.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>

#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "commands.h"
#include "obscura/io/image_files.h"
#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/border_repeatability.h"
#include "obscura/obfuscation/contact_sheet.h"
#include "obscura/obfuscation/label_render.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/resources.h"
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

struct InputImage {
  fs::path path;
  std::string name;  // relative name: outputs and label maps are found by it
};

// Files are taken as given (any extension: a non-image fails with a clear reason);
// folders contribute their image files, recursively, named relative to the folder.
std::vector<InputImage> collect_inputs(const std::vector<std::string>& inputs) {
  std::vector<InputImage> images;
  for (const std::string& input : inputs) {
    const fs::path path(input);
    if (fs::is_directory(path)) {
      for (ImageFile& file : list_image_files(path, ImageFileKind::kAny)) {
        images.push_back({std::move(file.path), std::move(file.name)});
      }
    } else {
      images.push_back({path, path.filename().string()});
    }
  }
  std::map<std::string, fs::path> seen;
  for (const InputImage& image : images) {
    const auto [it, inserted] = seen.emplace(image.name, image.path);
    if (!inserted) {
      fail("inputs {} and {} have the same name {}; outputs would overwrite each other", it->second.string(),
           image.path.string(), image.name);
    }
  }
  return images;
}

fs::path output_path(const fs::path& dir, const std::string& name, ImageFormat format) {
  fs::path relative(name);
  // "a.pbm.zst" is one image: drop both parts of a compressed input's extension.
  if (relative.extension() == ".zst") relative.replace_extension();
  relative.replace_extension(image_format_extension(format));
  return dir / relative;
}

ImageFormat choose_format(const std::string& requested, const ObfuscatedImage& result) {
  return requested == "auto" ? auto_image_format(result) : parse_image_format(requested);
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

struct Outcome {
  bool ok = false;
  std::string error;
  size_t bytes = 0;
  std::string format;
};

void run_batch(const ObfuscateOptions& options, const GlobalOptions& global) {
  if (options.out.empty()) fail("--out DIR is required");
  if (options.inputs.empty()) fail("no input images given");
  if (options.jobs < 0) fail("--jobs must be >= 0");
  if (options.format != "auto") parse_image_format(options.format);
  EncodeOptions encode;
  encode.jpeg_quality = options.jpeg_quality;
  encode.check();
  const ObfuscationScheme scheme{options.method, Params::parse(options.settings)};
  const fs::path models = models_dir(global.models_dir);
  const std::unique_ptr<Obfuscator> obfuscator = make_obfuscator(scheme, models);
  const std::vector<InputImage> images = collect_inputs(options.inputs);
  if (images.empty()) fail("no images found in the inputs");

  const fs::path out_dir(options.out);
  fs::create_directories(out_dir);
  if (!options.labels_out.empty()) fs::create_directories(options.labels_out);
  nlohmann::json record = {{"obscura_version", OBSCURA_VERSION},
                           {"scheme", obfuscator->scheme().to_json()},
                           {"scheme_string", obfuscator->scheme().to_string()},
                           {"seed", options.seed},
                           {"format", options.format}};
  write_file_atomic(out_dir / "obfuscation.json", record.dump(2) + "\n");

  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const int jobs = static_cast<int>(std::min<size_t>(options.jobs > 0 ? options.jobs : cores, images.size()));
  // Parallelism comes from the images; OpenCV's own threads would only compete.
  if (jobs > 1) cv::setNumThreads(1);

  std::vector<Outcome> outcomes(images.size());
  std::atomic<size_t> next{0};
  std::mutex progress_mutex;
  size_t done = 0;
  Progress progress("obfuscate", images.size(), global.quiet);
  const auto start = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (size_t i = next++; i < images.size(); i = next++) {
      Outcome& outcome = outcomes[i];
      try {
        const cv::Mat image = read_image(images[i].path);
        const ObfuscationContext context{models, options.seed, images[i].name};
        const ObfuscatedImage result = obfuscator->apply(image, context);
        const ImageFormat format = choose_format(options.format, result);
        const std::string bytes = encode_image(result.image, format, encode);
        const fs::path target = output_path(out_dir, images[i].name, format);
        fs::create_directories(target.parent_path());
        write_file_atomic(target, bytes);
        if (!options.labels_out.empty() && !result.labels.empty()) {
          double max_label = 0;
          cv::minMaxLoc(result.labels, nullptr, &max_label);
          if (max_label > 65535) fail("more than 65536 segments: cannot store them as a 16-bit PNG");
          cv::Mat labels16;
          result.labels.convertTo(labels16, CV_16U);
          const fs::path labels_target = output_path(options.labels_out, images[i].name, ImageFormat::png);
          fs::create_directories(labels_target.parent_path());
          write_image(labels_target, labels16, ImageFormat::png);
        }
        outcome.ok = true;
        outcome.bytes = bytes.size();
        outcome.format = std::string(image_format_name(format));
      } catch (const Error& e) {
        outcome.error = e.what();
      } catch (const cv::Exception& e) {
        outcome.error = fmt::format("{}: OpenCV error: {}", images[i].path.string(), e.err);
      } catch (const std::exception& e) {
        outcome.error = fmt::format("{}: {}", images[i].path.string(), e.what());
      }
      std::lock_guard lock(progress_mutex);
      progress.update(++done);
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < jobs; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& thread : threads) thread.join();
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  size_t written = 0, total_bytes = 0;
  std::map<std::string, size_t> formats;
  nlohmann::json failures = nlohmann::json::array();
  for (size_t i = 0; i < images.size(); ++i) {
    if (outcomes[i].ok) {
      ++written;
      total_bytes += outcomes[i].bytes;
      ++formats[outcomes[i].format];
    } else {
      failures.push_back({{"input", images[i].path.string()}, {"error", outcomes[i].error}});
    }
  }
  nlohmann::json summary = {{"scheme", obfuscator->scheme().to_string()},
                            {"out", out_dir.string()},
                            {"images", images.size()},
                            {"written", written},
                            {"failed", failures},
                            {"formats", formats},
                            {"mean_bytes", written ? static_cast<double>(total_bytes) / written : 0.0},
                            {"seconds", seconds},
                            {"jobs", jobs}};
  std::printf("%s\n", summary.dump(2).c_str());
  if (!global.quiet) {
    std::fprintf(stderr, "obfuscate: %zu of %zu images written to %s, mean %.1f kB per image\n", written,
                 images.size(), out_dir.string().c_str(), written ? total_bytes / 1000.0 / written : 0.0);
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
  const std::vector<InputImage> images = collect_inputs(options.inputs);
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
  const std::string name = input.filename().string();

  // The labels method renders label maps made elsewhere; the sheet feeds it the fine
  // segmentation, written to a temporary folder.
  const fs::path label_dir = fs::temp_directory_path() / fmt::format("obscura_contact_sheet_{}", ::getpid());
  fs::create_directories(label_dir);
  struct Entry {
    std::string title;
    std::string scheme;
  };
  const std::string dir = label_dir.string();
  const std::vector<Entry> entries = {
      {"original", "original"},
      {"blur ksize=41", "blur(ksize=41)"},
      {"blur ksize=81", "blur(ksize=81)"},
      {"pixelize factor=10", "pixelize(factor=10)"},
      {"pixelize factor=20", "pixelize(factor=20)"},
      {"canny", "canny"},
      {"edges-ldc", "edges-ldc"},
      {"segment coarse masks", "segment(granularity=coarse,render=masks)"},
      {"segment coarse borders", "segment(granularity=coarse,render=borders)"},
      {"segment fine masks", "segment(granularity=fine,render=masks)"},
      {"segment fine borders", "segment(granularity=fine,render=borders)"},
      {"segment fine borders text-filter", "segment(granularity=fine,render=borders,text-filter=1)"},
      {"labels semantic (fine map)", "labels(dir=" + dir + ",render=semantic)"},
      {"labels random (fine map)", "labels(dir=" + dir + ",render=random)"},
      {"anonymize single box", "anonymize(fill=single,shape=box)"},
      {"anonymize inpaint refined", "anonymize(fill=inpaint,shape=refined)"},
  };
  std::vector<ContactSheetTile> tiles;
  Progress progress("contact sheet", entries.size(), global.quiet);
  try {
    for (size_t i = 0; i < entries.size(); ++i) {
      const auto obfuscator = make_obfuscator(ObfuscationScheme::parse(entries[i].scheme), models);
      const ObfuscatedImage result = obfuscator->apply(image, {models, options.seed, name});
      if (entries[i].scheme == "segment(granularity=fine,render=masks)") {
        cv::Mat labels16;
        result.labels.convertTo(labels16, CV_16U);
        write_image(output_path(label_dir, name, ImageFormat::png), labels16, ImageFormat::png);
      }
      tiles.push_back({entries[i].title, result.image});
      progress.update(i + 1);
    }
  } catch (...) {
    fs::remove_all(label_dir);
    throw;
  }
  fs::remove_all(label_dir);
  progress.finish();
  const cv::Mat sheet = make_contact_sheet(tiles, 4, 400);
  // The largest quality that keeps the sheet under 300 kB.
  constexpr size_t kBudget = 300'000;
  std::string bytes;
  int quality = 90;
  for (; quality >= 30; quality -= 5) {
    EncodeOptions encode;
    encode.jpeg_quality = quality;
    bytes = encode_image(sheet, ImageFormat::jpg, encode);
    if (bytes.size() < kBudget) break;
  }
  if (bytes.size() >= kBudget) fail("contact sheet does not fit in {} bytes even at JPEG quality 30", kBudget);
  write_file_atomic(options.contact_sheet, bytes);
  const nlohmann::json summary = {{"contact_sheet", options.contact_sheet},
                                  {"bytes", bytes.size()},
                                  {"jpeg_quality", quality},
                                  {"tiles", tiles.size()},
                                  {"size", {sheet.cols, sheet.rows}}};
  std::printf("%s\n", summary.dump(2).c_str());
}

}  // namespace

void add_obfuscate_command(CLI::App& app, const GlobalOptions& global) {
  auto options = std::make_shared<ObfuscateOptions>();
  CLI::App* command = app.add_subcommand(
      "obfuscate",
      "Obfuscate images with one of the paper's schemes (query and reference images alike).\n"
      "Outputs keep their relative names under --out; DIR/obfuscation.json records the scheme.\n"
      "Prints a JSON summary (images, failures, mean bytes per image) on stdout. A failed image\n"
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
