#include "obscura/sfm/obfuscated_reconstruction.h"

#include <algorithm>

#include "obscura/features/extractor.h"
#include "obscura/features/matcher.h"
#include "obscura/io/colmap_model.h"
#include "obscura/io/image_codec.h"
#include "obscura/io/image_files.h"
#include "obscura/obfuscation/batch_obfuscation.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/util/error.h"
#include "obscura/util/parallel.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

constexpr const char* kObfuscatedSuffix = ".png";

// Obscura's matches of the chosen pairs, named as the obfuscated images COLMAP reads.
ColmapImportedMatches match_obfuscated(const std::vector<ImageFile>& images, const std::vector<Features>& features,
                                       const std::vector<Features>& retrieval, const ObfuscatedSfmOptions& options,
                                       const std::string& extractor) {
  const int count = static_cast<int>(images.size());
  const std::vector<std::pair<int, int>> pairs =
      count <= options.pairs.exhaustive_max_images
          ? all_image_pairs(count)
          : retrieval_image_pairs(retrieval, options.pairs.neighbors, options.pairs.seed);
  ColmapImportedMatches imported;
  for (size_t i = 0; i < images.size(); ++i) {
    imported.keypoints[images[i].name + kObfuscatedSuffix] = features[i].keypoints;
  }
  imported.pairs.resize(pairs.size());
  // As the localizer matches (the extractor's matcher settings), but every match kept:
  // COLMAP's verification and the mapper want them all.
  MatcherOptions matcher = MatcherOptions::for_extractor(extractor);
  matcher.top_n = 0;
  parallel_for(pairs.size(), options.jobs, [&](size_t p) {
    const auto [i, j] = pairs[p];
    ColmapPairMatches& pair = imported.pairs[p];
    pair.image1 = images[static_cast<size_t>(i)].name + kObfuscatedSuffix;
    pair.image2 = images[static_cast<size_t>(j)].name + kObfuscatedSuffix;
    pair.matches = match_features(features[static_cast<size_t>(i)], features[static_cast<size_t>(j)], matcher);
  });
  return imported;
}

}  // namespace

void ObfuscatedSfmOptions::check() const {
  if (!fs::is_directory(images_dir)) fail("--images: {} is not a folder", images_dir.string());
  if (workspace.empty()) fail("sfm workspace: expected a folder path");
  if (jobs < 1) fail("--jobs must be at least 1, got {}", jobs);
  if (feature_source != "auto" && feature_source != "colmap" && feature_source != "obscura") {
    fail("--sfm-features: expected auto, colmap or obscura, got '{}'", feature_source);
  }
  if (features.imported_file()) {
    fail("--features {}: map sfm extracts its own features; imported (hloc) features are not supported here",
         features.extractor);
  }
  colmap.check();
  pairs.check();
}

ObfuscatedSfmSummary reconstruct_obfuscated(const ObfuscatedSfmOptions& options, const fs::path& out_dir,
                                            const ObfuscatedSfmProgress& progress) {
  options.check();
  // Fail on a missing program, an option the installed COLMAP lacks or bad extractor
  // settings before the (slow) obfuscation.
  check_colmap_installation(options.colmap, options.workspace);
  const std::vector<ImageFile> images = list_image_files(options.images_dir, ImageFileKind::kPhoto);
  if (images.size() < 2) {
    fail("--images: {} holds {} images; SfM needs at least 2", options.images_dir.string(), images.size());
  }
  const bool may_import = options.feature_source != "colmap";
  const std::unique_ptr<FeatureExtractor> extractor =
      may_import ? make_extractor(options.features.extractor, options.features.params, options.models_dir) : nullptr;
  const bool shortlist = static_cast<int>(images.size()) > options.pairs.exhaustive_max_images;
  const std::unique_ptr<FeatureExtractor> retrieval_extractor =
      may_import && shortlist ? make_extractor("rootsift", {}, options.models_dir) : nullptr;

  const std::unique_ptr<Obfuscator> obfuscator = make_obfuscator(options.obfuscation, options.models_dir);
  const fs::path obfuscated_dir = options.workspace / "images";
  fs::remove_all(obfuscated_dir);
  fs::create_directories(obfuscated_dir);
  BatchObfuscationOptions batch;
  batch.models_dir = options.models_dir;
  batch.seed = options.seed;
  batch.jobs = options.jobs;
  std::vector<Features> features(images.size()), retrieval(images.size());
  std::vector<char> two_valued(images.size(), 0);
  auto write = [&](size_t i, const cv::Mat&, const ObfuscatedImage& obfuscated) {
    const fs::path target = obfuscated_dir / (images[i].name + kObfuscatedSuffix);
    fs::create_directories(target.parent_path());
    write_image(target, obfuscated.image, ImageFormat::png);
    two_valued[i] = obfuscated.two_valued;
    if (!extractor || (options.feature_source == "auto" && !obfuscated.two_valued)) return;
    // As `map build` stores the image and extracts from what it stored, so these are the
    // features a map of these images holds.
    const cv::Mat stored =
        decode_image(encode_image(obfuscated.image, auto_image_format(obfuscated)), {}, images[i].name);
    features[i] = extractor->extract(stored);
    if (retrieval_extractor) retrieval[i] = retrieval_extractor->extract(stored);
  };
  obfuscate_batch(*obfuscator, images, batch, write, [&](size_t done, size_t total) {
    if (progress.obfuscated && done > 0) progress.obfuscated(done, total);
  });

  const bool all_two_valued = std::all_of(two_valued.begin(), two_valued.end(), [](char v) { return v != 0; });
  const bool import = options.feature_source == "obscura" || (options.feature_source == "auto" && all_two_valued);
  const fs::path raw = options.workspace / "model";
  ObfuscatedSfmSummary summary;
  if (import) {
    if (progress.step) progress.step("matching");
    const ColmapImportedMatches imported =
        match_obfuscated(images, features, retrieval, options, options.features.extractor);
    static_cast<ColmapRunSummary&>(summary) = run_colmap_reconstruction_from_matches(
        obfuscated_dir, options.workspace, raw, options.colmap, imported, progress.step);
    summary.feature_source = "obscura";
    summary.features = extractor->signature();
    summary.pairs = static_cast<int>(imported.pairs.size());
  } else {
    static_cast<ColmapRunSummary&>(summary) =
        run_colmap_reconstruction(obfuscated_dir, options.workspace, raw, options.colmap, progress.step);
    summary.feature_source = "colmap";
  }

  ColmapModel model = read_colmap_model(raw);
  const std::string suffix = kObfuscatedSuffix;
  for (auto& [id, image] : model.images) {
    if (image.name.size() > suffix.size() && image.name.ends_with(suffix)) image.name.resize(image.name.size() - suffix.size());
  }
  const fs::path partial = out_dir.string() + ".partial";
  fs::remove_all(partial);
  write_colmap_text(model, partial);
  fs::remove_all(out_dir);
  fs::rename(partial, out_dir);
  return summary;
}

}  // namespace obscura
