#include "obscura/io/image_files.h"
#include "obscura/sfm/obfuscated_reconstruction.h"

#include <mutex>

#include "obscura/io/colmap_model.h"
#include "obscura/io/image_codec.h"
#include "obscura/map/map_config.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/util/error.h"
#include "obscura/util/parallel.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

constexpr const char* kObfuscatedSuffix = ".png";

}  // namespace

void ObfuscatedSfmOptions::check() const {
  if (!fs::is_directory(images_dir)) fail("--images: {} is not a folder", images_dir.string());
  if (workspace.empty()) fail("sfm workspace: expected a folder path");
  if (jobs < 1) fail("--jobs must be at least 1, got {}", jobs);
  colmap.check();
}

ColmapRunSummary reconstruct_obfuscated(const ObfuscatedSfmOptions& options, const fs::path& out_dir,
                                        const ObfuscatedSfmProgress& progress) {
  options.check();
  // Fail on a missing program before the (slow) obfuscation.
  require_colmap(options.colmap);
  std::vector<fs::path> names;
  for (const ImageFile& file : list_image_files(options.images_dir, ImageFileKind::kPhoto)) names.push_back(file.name);
  if (names.size() < 2) fail("--images: {} holds {} images; SfM needs at least 2", options.images_dir.string(), names.size());

  const std::unique_ptr<Obfuscator> obfuscator = make_obfuscator(options.obfuscation, options.models_dir);
  const fs::path obfuscated_dir = options.workspace / "images";
  fs::remove_all(obfuscated_dir);
  fs::create_directories(obfuscated_dir);
  std::mutex progress_mutex;
  size_t done = 0;
  parallel_for(names.size(), options.jobs, [&](size_t i) {
    const std::string name = names[i].generic_string();
    const cv::Mat image = read_image(options.images_dir / names[i]);
    const ObfuscatedImage obfuscated =
        obfuscator->apply(image, {options.models_dir, image_seed(options.seed, name), name});
    const fs::path target = obfuscated_dir / (name + kObfuscatedSuffix);
    fs::create_directories(target.parent_path());
    write_image(target, obfuscated.image, ImageFormat::png);
    std::lock_guard lock(progress_mutex);
    ++done;
    if (progress.obfuscated) progress.obfuscated(done, names.size());
  });

  const fs::path raw = options.workspace / "model";
  ColmapRunSummary summary = run_colmap_reconstruction(obfuscated_dir, options.workspace, raw, options.colmap,
                                                       progress.step);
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
