#include "obscura/sfm/colmap_runner.h"

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "obscura/geometry/camera.h"
#include "obscura/io/colmap_model.h"
#include "obscura/util/error.h"
#include "obscura/util/subprocess.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

int count_images(const fs::path& dir) {
  int count = 0;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) ++count;
  }
  return count;
}

// COLMAP ends a failure with its reason ("ERROR: ..."): the last non-empty log line.
std::string last_log_line(const fs::path& log) {
  std::istringstream lines(file_tail(log, 4096));
  std::string line, last;
  while (std::getline(lines, line)) {
    const size_t start = line.find_first_not_of(" \t\r");
    if (start != std::string::npos) last = line.substr(start);
  }
  return last.empty() ? "no output" : last;
}

void run_step(const ColmapOptions& options, std::vector<std::string> arguments, const fs::path& log) {
  arguments.insert(arguments.begin(), options.executable);
  const int status = run_subprocess(arguments, log);
  if (status != 0) {
    fail("colmap {} failed (exit status {}): {} (log: {})", arguments[1], status, last_log_line(log), log.string());
  }
}

}  // namespace

void ColmapOptions::check() const {
  if (executable.empty()) fail("colmap executable: expected a program name or path");
  // Every COLMAP model reads back into Obscura (geometry/camera.h), so only the name and,
  // with known intrinsics, their count are checked, before COLMAP runs.
  CameraModel model;
  try {
    model = camera_model_from_name(camera_model);
  } catch (const Error& error) {
    fail("--camera-model: {}", error.what());
  }
  if (!camera_params.empty()) {
    const size_t count = std::count(camera_params.begin(), camera_params.end(), ',') + 1;
    if (count != static_cast<size_t>(camera_model_num_params(model))) {
      fail("--camera-params: {} values, but {} has {} ({})", count, camera_model, camera_model_num_params(model),
           camera_model_param_names(model));
    }
  }
  for (size_t start = 0; !camera_params.empty() && start <= camera_params.size();) {
    size_t end = camera_params.find(',', start);
    if (end == std::string::npos) end = camera_params.size();
    const std::string value = camera_params.substr(start, end - start);
    char* parsed_end = nullptr;
    std::strtod(value.c_str(), &parsed_end);
    if (value.empty() || parsed_end != value.c_str() + value.size()) {
      fail("--camera-params: expected comma-separated numbers, got '{}'", camera_params);
    }
    start = end + 1;
  }
  if (max_image_size < 0) fail("--max-image-size: expected >= 0 (0: COLMAP's default), got {}", max_image_size);
  if (max_num_features < 1) fail("--max-features: expected >= 1, got {}", max_num_features);
  if (matcher != "auto" && matcher != "exhaustive" && matcher != "sequential" && matcher != "vocab_tree") {
    fail("--matcher: expected auto, exhaustive, sequential or vocab_tree, got '{}'", matcher);
  }
  if (exhaustive_max_images < 2) fail("exhaustive_max_images: expected >= 2, got {}", exhaustive_max_images);
  if (matcher == "vocab_tree" && vocab_tree.empty()) fail("--matcher vocab_tree needs --vocab-tree FILE");
  if (!vocab_tree.empty() && !fs::is_regular_file(vocab_tree)) {
    fail("--vocab-tree: {} is not a file", vocab_tree.string());
  }
  if (min_num_matches < 1) fail("--min-matches: expected >= 1, got {}", min_num_matches);
  if (threads == 0 || threads < -1) fail("threads: expected -1 (all cores) or a positive count, got {}", threads);
}

void require_colmap(const ColmapOptions& options) {
  options.check();
  if (find_executable(options.executable).empty()) {
    fail("'{}' was not found on PATH: structure from motion needs COLMAP (Debian package colmap)",
         options.executable);
  }
}

std::string choose_matcher(const ColmapOptions& options, int num_images) {
  if (options.matcher != "auto") return options.matcher;
  if (num_images <= options.exhaustive_max_images) return "exhaustive";
  return options.vocab_tree.empty() ? "sequential" : "vocab_tree";
}

ColmapRunSummary run_colmap_reconstruction(const fs::path& images_dir, const fs::path& workspace,
                                           const fs::path& out_dir, const ColmapOptions& options,
                                           const ColmapStepCallback& step) {
  require_colmap(options);
  if (!fs::is_directory(images_dir)) fail("--images: {} is not a folder", images_dir.string());
  ColmapRunSummary summary;
  summary.images = count_images(images_dir);
  if (summary.images < 2) fail("--images: {} holds {} images; SfM needs at least 2", images_dir.string(), summary.images);
  summary.matcher = choose_matcher(options, summary.images);

  fs::create_directories(workspace);
  const fs::path database = workspace / "database.db";
  const fs::path sparse = workspace / "sparse";
  const fs::path log = workspace / "colmap.log";
  for (const fs::path& stale : {database, workspace / "database.db-shm", workspace / "database.db-wal", sparse}) {
    fs::remove_all(stale);
  }
  fs::create_directories(sparse);
  const std::string threads = std::to_string(options.threads);

  if (step) step("features");
  std::vector<std::string> extract = {"feature_extractor",
                                      "--database_path", database.string(),
                                      "--image_path", images_dir.string(),
                                      "--ImageReader.camera_model", options.camera_model,
                                      "--ImageReader.single_camera", options.single_camera ? "1" : "0",
                                      "--SiftExtraction.use_gpu", "0",
                                      "--SiftExtraction.num_threads", threads,
                                      "--SiftExtraction.max_num_features", std::to_string(options.max_num_features)};
  if (!options.camera_params.empty()) {
    extract.insert(extract.end(), {"--ImageReader.camera_params", options.camera_params});
  }
  if (options.max_image_size > 0) {
    extract.insert(extract.end(), {"--SiftExtraction.max_image_size", std::to_string(options.max_image_size)});
  }
  run_step(options, extract, log);

  if (step) step("matching");
  std::vector<std::string> match = {summary.matcher + "_matcher", "--database_path", database.string(),
                                    "--SiftMatching.use_gpu", "0", "--SiftMatching.num_threads", threads};
  if (summary.matcher == "vocab_tree") {
    match.insert(match.end(), {"--VocabTreeMatching.vocab_tree_path", options.vocab_tree.string()});
  }
  run_step(options, match, log);

  if (step) step("mapping");
  run_step(options,
           {"mapper", "--database_path", database.string(), "--image_path", images_dir.string(), "--output_path",
            sparse.string(), "--Mapper.num_threads", threads, "--Mapper.min_num_matches",
            std::to_string(options.min_num_matches)},
           log);

  // COLMAP writes one numbered folder per reconstruction; keep the largest.
  std::optional<ColmapModel> best;
  for (const fs::directory_entry& entry : fs::directory_iterator(sparse)) {
    if (!entry.is_directory()) continue;
    ColmapModel model = read_colmap_model(entry.path());
    ++summary.models;
    if (!best || model.images.size() > best->images.size()) best = std::move(model);
  }
  if (!best || best->images.empty()) {
    fail("colmap mapper registered no images of {} (too few matches between the images?); see {}",
         images_dir.string(), log.string());
  }
  summary.registered = static_cast<int>(best->images.size());
  const fs::path partial = out_dir.string() + ".partial";
  fs::remove_all(partial);
  write_colmap_text(*best, partial);
  fs::remove_all(out_dir);
  fs::rename(partial, out_dir);
  return summary;
}

}  // namespace obscura
