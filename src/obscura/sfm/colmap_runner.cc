#include "obscura/sfm/colmap_runner.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/ranges.h>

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

// Where a run keeps COLMAP's files; what an earlier run left there is removed.
struct ColmapWorkspace {
  fs::path root, database, sparse, log;
  fs::path empty_features, pairs;  // of imported matches

  explicit ColmapWorkspace(const fs::path& folder)
      : root(folder), database(folder / "database.db"), sparse(folder / "sparse"), log(folder / "colmap.log"),
        empty_features(folder / "empty_features"), pairs(folder / "pairs.txt") {}

  void clear() const {
    fs::create_directories(root);
    for (const fs::path& stale :
         {database, root / "database.db-shm", root / "database.db-wal", sparse, empty_features, pairs}) {
      fs::remove_all(stale);
    }
    fs::create_directories(sparse);
  }
};

std::vector<std::string> image_reader_arguments(const ColmapOptions& options) {
  std::vector<std::string> arguments = {"--ImageReader.camera_model", options.camera_model,
                                        "--ImageReader.single_camera", options.single_camera ? "1" : "0"};
  if (!options.camera_params.empty()) {
    arguments.insert(arguments.end(), {"--ImageReader.camera_params", options.camera_params});
  }
  return arguments;
}

ColmapCommand mapper_command(const ColmapOptions& options, const fs::path& images_dir, const ColmapWorkspace& work) {
  ColmapCommand command = {
      "mapping",
      {"mapper", "--database_path", work.database.string(), "--image_path", images_dir.string(), "--output_path",
       work.sparse.string(), "--Mapper.num_threads", std::to_string(options.threads), "--Mapper.min_num_matches",
       std::to_string(options.min_num_matches)}};
  if (options.fix_intrinsics) {
    command.arguments.insert(command.arguments.end(), {"--Mapper.ba_refine_focal_length", "0",
                                                       "--Mapper.ba_refine_extra_params", "0"});
  }
  return command;
}

int checked_image_count(const fs::path& images_dir) {
  if (!fs::is_directory(images_dir)) fail("--images: {} is not a folder", images_dir.string());
  const int images = count_images(images_dir);
  if (images < 2) fail("--images: {} holds {} images; SfM needs at least 2", images_dir.string(), images);
  return images;
}

// COLMAP writes one numbered folder per reconstruction; the largest is written to `out_dir`.
void keep_largest_model(const ColmapWorkspace& work, const fs::path& images_dir, const fs::path& out_dir,
                        ColmapRunSummary* summary) {
  std::optional<ColmapModel> best;
  for (const fs::directory_entry& entry : fs::directory_iterator(work.sparse)) {
    if (!entry.is_directory()) continue;
    ColmapModel model = read_colmap_model(entry.path());
    ++summary->models;
    if (!best || model.images.size() > best->images.size()) best = std::move(model);
  }
  if (!best || best->images.empty()) {
    fail("colmap mapper registered no images of {} (too few matches between the images?); see {}",
         images_dir.string(), work.log.string());
  }
  summary->registered = static_cast<int>(best->images.size());
  const fs::path partial = out_dir.string() + ".partial";
  fs::remove_all(partial);
  write_colmap_text(*best, partial);
  fs::remove_all(out_dir);
  fs::rename(partial, out_dir);
}

void run_commands(const ColmapOptions& options, const std::vector<ColmapCommand>& commands, const fs::path& log,
                  const ColmapStepCallback& step) {
  for (const ColmapCommand& command : commands) {
    if (step) step(command.step);
    run_step(options, command.arguments, log);
  }
}

// The option names ("--Mapper.num_threads") a `colmap COMMAND -h` listing holds.
std::set<std::string> listed_options(const fs::path& help) {
  std::set<std::string> names;
  std::ifstream in(help);
  std::string token;
  while (in >> token) {
    if (token.starts_with("--")) names.insert(token);
  }
  return names;
}


// The commands of the SIFT path: COLMAP's extraction, `matcher` matching, mapping.
std::vector<ColmapCommand> sift_commands(const ColmapOptions& options, const fs::path& images_dir,
                                         const ColmapWorkspace& work, const std::string& matcher) {
  const std::string threads = std::to_string(options.threads);
  std::vector<std::string> extract = {"feature_extractor", "--database_path", work.database.string(), "--image_path",
                                      images_dir.string()};
  const std::vector<std::string> reader = image_reader_arguments(options);
  extract.insert(extract.end(), reader.begin(), reader.end());
  extract.insert(extract.end(), {"--SiftExtraction.use_gpu", "0", "--SiftExtraction.num_threads", threads,
                                 "--SiftExtraction.max_num_features", std::to_string(options.max_num_features)});
  if (options.max_image_size > 0) {
    extract.insert(extract.end(), {"--SiftExtraction.max_image_size", std::to_string(options.max_image_size)});
  }
  std::vector<std::string> match = {matcher + "_matcher", "--database_path", work.database.string(),
                                    "--SiftMatching.use_gpu", "0", "--SiftMatching.num_threads", threads};
  if (matcher == "vocab_tree") {
    match.insert(match.end(), {"--VocabTreeMatching.vocab_tree_path", options.vocab_tree.string()});
  }
  return {{"features", extract}, {"matching", match}, mapper_command(options, images_dir, work)};
}

// The commands of the import path: images and cameras, verification, mapping.
std::vector<ColmapCommand> import_commands(const ColmapOptions& options, const fs::path& images_dir,
                                           const ColmapWorkspace& work) {
  std::vector<std::string> import = {"feature_importer", "--database_path", work.database.string(), "--image_path",
                                     images_dir.string(), "--import_path", work.empty_features.string()};
  const std::vector<std::string> reader = image_reader_arguments(options);
  import.insert(import.end(), reader.begin(), reader.end());
  // hloc's verification settings: matches of renderings of two-valued images have lower
  // inlier ratios than SIFT on photos, and more RANSAC trials find their models.
  std::vector<std::string> verify = {
      "matches_importer", "--database_path", work.database.string(), "--match_list_path", work.pairs.string(),
      "--match_type", "pairs", "--SiftMatching.use_gpu", "0", "--SiftMatching.num_threads",
      std::to_string(options.threads), "--SiftMatching.max_num_trials", "20000", "--SiftMatching.min_inlier_ratio",
      "0.1", "--SiftMatching.min_num_inliers", std::to_string(options.min_num_matches)};
  // Registration as loose as the verification, and points seen in two images only kept
  // for it: segment-border matches form short tracks. With COLMAP's defaults (30 inliers,
  // an inlier ratio of 0.25, two-view tracks ignored) fountain-P11's end images do not
  // register, and the 9-image model is then discarded as smaller than min_model_size (10).
  ColmapCommand map = mapper_command(options, images_dir, work);
  map.arguments.insert(map.arguments.end(),
                       {"--Mapper.abs_pose_min_num_inliers", std::to_string(options.min_num_matches),
                        "--Mapper.abs_pose_min_inlier_ratio", "0.1", "--Mapper.tri_ignore_two_view_tracks", "0",
                        "--Mapper.min_model_size", "3"});
  return {{"features", import}, {"verification", verify}, map};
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
  if (fix_intrinsics && camera_params.empty()) fail("--fix-intrinsics needs the intrinsics as --camera-params");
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

void check_colmap_options(const ColmapOptions& options, const std::vector<ColmapCommand>& commands,
                          const fs::path& log) {
  std::map<std::string, std::set<std::string>> known;
  std::vector<std::string> missing;
  for (const ColmapCommand& command : commands) {
    const std::string& name = command.arguments.at(0);
    if (!known.count(name)) {
      const fs::path help = log.string() + "." + name + ".help";
      fs::remove(help);
      const int status = run_subprocess({options.executable, name, "-h"}, help);
      if (status != 0) fail("colmap {} -h failed (exit status {}): {}", name, status, last_log_line(help));
      known[name] = listed_options(help);
      fs::remove(help);
    }
    for (const std::string& argument : command.arguments) {
      if (argument.starts_with("--") && !known[name].count(argument)) missing.push_back(name + " " + argument);
    }
  }
  if (!missing.empty()) {
    fail("the installed COLMAP ('{}') lacks option{} {}: Obscura drives COLMAP 3.8's command line (later versions "
         "renamed SiftExtraction.* and SiftMatching.* to FeatureExtraction.* and FeatureMatching.*)",
         options.executable, missing.size() == 1 ? "" : "s", fmt::format("{}", fmt::join(missing, ", ")));
  }
}

void check_colmap_installation(const ColmapOptions& options, const fs::path& workspace) {
  require_colmap(options);
  const ColmapWorkspace work(workspace);
  fs::create_directories(workspace);
  std::vector<ColmapCommand> commands = sift_commands(options, "images", work, choose_matcher(options, 2));
  for (ColmapCommand& command : import_commands(options, "images", work)) commands.push_back(std::move(command));
  check_colmap_options(options, commands, work.log);
}

ColmapRunSummary run_colmap_reconstruction(const fs::path& images_dir, const fs::path& workspace,
                                           const fs::path& out_dir, const ColmapOptions& options,
                                           const ColmapStepCallback& step) {
  require_colmap(options);
  ColmapRunSummary summary;
  summary.images = checked_image_count(images_dir);
  summary.matcher = choose_matcher(options, summary.images);

  const ColmapWorkspace work(workspace);
  const std::vector<ColmapCommand> commands = sift_commands(options, images_dir, work, summary.matcher);
  work.clear();
  check_colmap_options(options, commands, work.log);
  run_commands(options, {commands[0], commands[1]}, work.log, step);
  summary.database = read_colmap_database_summary(work.database);
  run_commands(options, {commands[2]}, work.log, step);
  keep_largest_model(work, images_dir, out_dir, &summary);
  return summary;
}

ColmapRunSummary run_colmap_reconstruction_from_matches(const fs::path& images_dir, const fs::path& workspace,
                                                        const fs::path& out_dir, const ColmapOptions& options,
                                                        const ColmapImportedMatches& imported,
                                                        const ColmapStepCallback& step) {
  require_colmap(options);
  ColmapRunSummary summary;
  summary.images = checked_image_count(images_dir);
  summary.matcher = "imported";

  const ColmapWorkspace work(workspace);
  const std::vector<ColmapCommand> commands = import_commands(options, images_dir, work);
  work.clear();
  check_colmap_options(options, commands, work.log);
  // feature_importer reads one SIFT text file per image; empty ones ("0 keypoints, 128-D")
  // make it add the images and cameras only.
  for (const auto& [name, keypoints] : imported.keypoints) {
    const fs::path file = work.empty_features / (name + ".txt");
    fs::create_directories(file.parent_path());
    std::ofstream(file) << "0 128\n";
  }
  {
    std::ofstream pairs(work.pairs);
    for (const ColmapPairMatches& pair : imported.pairs) pairs << pair.image1 << ' ' << pair.image2 << '\n';
    if (!pairs) fail("{}: cannot write the pair list", work.pairs.string());
  }
  run_commands(options, {commands[0]}, work.log, step);
  if (step) step("import");
  write_colmap_keypoints_and_matches(work.database, imported.keypoints, imported.pairs);
  run_commands(options, {commands[1]}, work.log, step);
  summary.database = read_colmap_database_summary(work.database);
  run_commands(options, {commands[2]}, work.log, step);
  keep_largest_model(work, images_dir, out_dir, &summary);
  return summary;
}

}  // namespace obscura
