// obscura match: extract and match local features between two images and draw them.
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "obscura/eval/accuracy.h"
#include "obscura/eval/true_matches.h"
#include "obscura/features/draw_matches.h"
#include "obscura/features/epipolar_error.h"
#include "obscura/features/extractor.h"
#include "obscura/features/matcher.h"
#include "obscura/io/colmap_model.h"
#include "obscura/io/image_codec.h"
#include "obscura/map/hloc_export.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/util/error.h"
#include "obscura/util/resources.h"
#include "obscura/util/stopwatch.h"

namespace obscura::cli {
namespace {

namespace fs = std::filesystem;

struct MatchArguments {
  std::string extractor = "sift";
  std::vector<std::string> extractor_params;
  std::vector<std::string> matcher_params;
  std::string image_a, image_b;
  std::string out;
  std::string model;
  std::string export_dir;
  double threshold = 2.0;
  bool json = false;
  std::string obfuscation;    // scheme for both images ("" / "original": none)
  std::string obfuscation_b;  // scheme for image B when it differs
  uint64_t seed = 0;
};

cv::Mat read_input(const std::string& path) {
  if (!fs::is_regular_file(path)) fail("{}: no such image file", path);
  return read_image(path);
}

// The visualisation's format, from the --out file name.
ImageFormat output_format(const std::string& out) {
  std::string extension = fs::path(out).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == ".jpg" || extension == ".jpeg") return ImageFormat::jpg;
  if (extension == ".png") return ImageFormat::png;
  fail("--out {}: give a file name ending in .jpg, .jpeg or .png", out);
}

const ColmapImage& find_in_model(const ColmapModel& model, const std::string& model_dir,
                                 const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  if (const ColmapImage* image = model.find_image(name)) return *image;
  for (const auto& [id, image] : model.images) {
    if (fs::path(image.name).filename() == name) return image;
  }
  fail("{}: the model has no image named {}", model_dir, name);
}

void run(const MatchArguments& args, const GlobalOptions& global) {
  if (args.threshold <= 0) fail("--threshold must be > 0, got {}", args.threshold);
  const ImageFormat format = output_format(args.out);

  const Params extractor_params = Params::parse(args.extractor_params, "--set");
  const auto extractor = make_extractor(args.extractor, extractor_params, models_dir(global.models_dir));
  const std::string name_a = fs::path(args.image_a).filename().string();
  const std::string name_b = fs::path(args.image_b).filename().string();
  if (!args.export_dir.empty() && name_a == name_b) {
    fail("--export-h5: both images are named {}; hloc's files name images by file name", name_a);
  }
  const MatcherOptions options = MatcherOptions::from_params(
      Params::parse(args.matcher_params, "--match"), MatcherOptions::for_extractor(args.extractor));
  cv::Mat image_a = read_input(args.image_a);
  cv::Mat image_b = read_input(args.image_b);
  const fs::path models = models_dir(global.models_dir);
  const std::string scheme_a = args.obfuscation.empty() ? "original" : args.obfuscation;
  const std::string scheme_b = args.obfuscation_b.empty() ? scheme_a : args.obfuscation_b;
  const auto obfuscate = [&](const std::string& scheme_text, const cv::Mat& image, const std::string& path) {
    const ObfuscationScheme scheme = ObfuscationScheme::parse(scheme_text);
    if (scheme.method == "original") return image;
    const auto obfuscator = make_obfuscator(scheme, models);
    return obfuscator->apply(image, {models, args.seed, fs::path(path).filename().string()}).image;
  };
  image_a = obfuscate(scheme_a, image_a, args.image_a);
  image_b = obfuscate(scheme_b, image_b, args.image_b);

  Stopwatch stopwatch;
  const Features features_a = extractor->extract(image_a);
  const Features features_b = extractor->extract(image_b);
  const double extract_ms = stopwatch.lap_ms() / 2;
  const std::vector<Match> matches = match_features(features_a, features_b, options);
  const double match_ms = stopwatch.lap_ms();

  std::vector<MatchVerdict> verdicts;
  int consistent = 0;
  std::vector<double> consistent_errors;  // how precise the correct matches are
  double chance_consistent = 0;           // as many as the same keypoints paired at random give
  if (!args.model.empty()) {
    const ColmapModel model = read_colmap_model(args.model);
    const ColmapImage& a = find_in_model(model, args.model, args.image_a);
    const ColmapImage& b = find_in_model(model, args.model, args.image_b);
    const EpipolarError epipolar(model.camera_of(a), a.cam_from_world, model.camera_of(b), b.cam_from_world);
    if (const auto judged = true_matches(model.camera_of(a), a.cam_from_world, model.camera_of(b), b.cam_from_world,
                                         matched_pixels(features_a, features_b, matches), args.threshold)) {
      chance_consistent = judged->by_chance;
    }
    for (double distance : epipolar.match_distances(features_a, features_b, matches)) {
      const bool correct = distance < args.threshold;
      consistent += correct;
      if (correct) consistent_errors.push_back(distance);
      verdicts.push_back(correct ? MatchVerdict::kCorrect : MatchVerdict::kWrong);
    }
  }

  if (!args.export_dir.empty()) {
    HlocExport data;
    const FeatureConfig config{args.extractor, extractor_params};
    data.features = {{name_a, features_a}, {name_b, features_b}};
    data.uncertainty = {{name_a, hloc_keypoint_uncertainty(config, image_a.size())},
                        {name_b, hloc_keypoint_uncertainty(config, image_b.size())}};
    data.pairs = {{name_a, name_b}};
    data.matches = {{name_a, name_b, features_a.size(), matches}};
    write_hloc_export(args.export_dir, data);
  }

  const cv::Mat canvas = draw_matches(image_a, features_a, image_b, features_b, matches, verdicts);
  write_image(args.out, canvas, format);

  if (args.json) {
    nlohmann::json report = {{"image_a", args.image_a},
                             {"image_b", args.image_b},
                             {"extractor", extractor->signature()},
                             {"keypoints_a", features_a.size()},
                             {"keypoints_b", features_b.size()},
                             {"matches", matches.size()},
                             {"obfuscation_a", scheme_a},
                             {"obfuscation_b", scheme_b},
                             {"extract_ms_per_image", extract_ms},
                             {"match_ms", match_ms},
                             {"out", args.out}};
    if (!args.export_dir.empty()) report["export_h5"] = args.export_dir;
    if (!args.model.empty()) {
      report["threshold_px"] = args.threshold;
      report["consistent"] = consistent;
      report["inconsistent"] = static_cast<int>(matches.size()) - consistent;
      report["consistent_fraction"] = matches.empty() ? 0.0 : static_cast<double>(consistent) / matches.size();
      report["chance_consistent"] = chance_consistent;
      if (!consistent_errors.empty()) report["consistent_median_error_px"] = median_with_failures(consistent_errors);
    }
    std::printf("%s\n", report.dump(2).c_str());
  } else {
    std::printf("%s: %zu keypoints, %s: %zu keypoints\n", args.image_a.c_str(), features_a.size(),
                args.image_b.c_str(), features_b.size());
    std::printf("%zu matches (%s", matches.size(), extractor->name().c_str());
    if (scheme_a != "original" || scheme_b != "original") {
      std::printf(", obfuscation %s / %s", scheme_a.c_str(), scheme_b.c_str());
    }
    std::printf(")\n");
    if (!args.model.empty()) {
      std::printf("%d consistent with the model's poses (Sampson error < %g px), %zu not (%.1f%%); chance alone "
                  "gives %.1f\n",
                  consistent, args.threshold, matches.size() - consistent,
                  matches.empty() ? 0.0 : 100.0 * consistent / matches.size(), chance_consistent);
    }
    std::printf("wrote %s\n", args.out.c_str());
    if (!args.export_dir.empty()) {
      std::printf("wrote %s/features.h5, matches.h5, pairs.txt (as hloc reads them)\n", args.export_dir.c_str());
    }
  }
}

}  // namespace

void add_match_command(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<MatchArguments>();
  CLI::App* cmd = app.add_subcommand(
      "match",
      "Extract local features in two images, match them and draw the matches. With --model "
      "(a COLMAP model holding both images), matches within --threshold px (Sampson error) of "
      "the epipolar geometry of the known poses are drawn green, others red, and counted.");
  cmd->add_option("--features", args->extractor, "Extractor: sift, rootsift, akaze, orb, xfeat")
      ->check(CLI::IsMember(extractor_names()))
      ->capture_default_str();
  cmd->add_option("--set", args->extractor_params,
                  "Extractor option key=value (max_keypoints, max_size, even, cells; xfeat: mode, "
                  "threshold, nms_size, tile_overlap; sift: contrast_threshold; ...); repeatable")
      ->allow_extra_args(false);
  cmd->add_option("--match", args->matcher_params,
                  "Matcher option key=value (ratio, mutual, min_cosine, max_hamming, top_n, search, "
                  "flann_checks, seed); repeatable")
      ->allow_extra_args(false);
  cmd->add_option("IMAGE_A", args->image_a, "First image")->required();
  cmd->add_option("IMAGE_B", args->image_b, "Second image")->required();
  cmd->add_option("--out", args->out, "Visualisation to write (.jpg or .png)")->required();
  cmd->add_option("--model", args->model, "COLMAP sparse model folder with both images' poses");
  cmd->add_option("--export-h5", args->export_dir,
                  "Also write DIR/features.h5 (descriptors L2-normalised, scales, oris, keypoint uncertainty), "
                  "DIR/matches.h5 and DIR/pairs.txt for hloc, images named by file name");
  cmd->add_option("--threshold", args->threshold, "Sampson error in px below which a match is correct")
      ->capture_default_str();
  cmd->add_option("--obfuscation", args->obfuscation,
                  "Obfuscate both images first with this scheme, e.g. canny or "
                  "'segment(granularity=fine,render=borders)' (see obscura obfuscate --list); "
                  "the matches are drawn on the obfuscated images");
  cmd->add_option("--obfuscation-b", args->obfuscation_b,
                  "Scheme for IMAGE_B when it differs from --obfuscation ('original': none)");
  cmd->add_option("--seed", args->seed, "Seed for the obfuscation (random segment colours)")
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "Print the counts as JSON");
  cmd->callback([args, &global] { run(*args, global); });
}

}  // namespace obscura::cli
