#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "obscura/features/features.h"
#include "obscura/sfm/colmap_database.h"

namespace obscura {

// How the `colmap` program (COLMAP 3.x, CPU) reconstructs a folder of images.
struct ColmapOptions {
  std::string executable = "colmap";  // a name looked up on PATH, or a path
  std::string camera_model = "SIMPLE_RADIAL";
  bool single_camera = false;  // one camera for every image (photos from one device)
  // Known intrinsics as COLMAP's comma-separated parameters of `camera_model` (e.g.
  // "fx,fy,cx,cy" for PINHOLE), the starting point of the bundle adjustment; empty:
  // estimated. COLMAP keeps the principal point fixed, so a known one avoids an
  // orientation bias of (offset / focal) radians.
  std::string camera_params;
  // Keep the intrinsics at `camera_params` in bundle adjustment (a calibrated device):
  // weak matches (two-valued images) otherwise let the focal length drift by percents.
  bool fix_intrinsics = false;
  int max_image_size = 0;      // SIFT runs on images downscaled to this long side; 0: COLMAP's default
  int max_num_features = 4096;
  // Pair selection: "auto" matches all pairs up to `exhaustive_max_images` images, above
  // that vocabulary-tree retrieval when `vocab_tree` is given, else sequential overlap.
  std::string matcher = "auto";  // auto | exhaustive | sequential | vocab_tree
  int exhaustive_max_images = 200;
  std::filesystem::path vocab_tree;  // COLMAP vocabulary tree file, for vocab_tree
  int min_num_matches = 15;          // image pairs with fewer verified matches are ignored
  int threads = -1;                  // -1: all cores

  void check() const;
};

// Checks the options and that the program exists; throws a clear reason otherwise.
void require_colmap(const ColmapOptions& options);

// The matcher `auto` resolves to for `num_images` images.
std::string choose_matcher(const ColmapOptions& options, int num_images);

struct ColmapRunSummary {
  int images = 0;      // in the image folder
  int registered = 0;  // in the model written
  int models = 0;      // reconstructions COLMAP produced (the largest is kept)
  std::string matcher;  // COLMAP's matcher, or "imported" for matches given to COLMAP
  ColmapDatabaseSummary database;  // what the database held when the mapper ran
};

// Called with the step about to run: "features", "matching", then "import" and
// "verification" for imported matches, "mapping".
using ColmapStepCallback = std::function<void(const std::string& step)>;

// One run of the `colmap` program: its command and arguments (program name excluded).
struct ColmapCommand {
  std::string step;  // as reported to ColmapStepCallback
  std::vector<std::string> arguments;
};

// Asks the installed COLMAP for the options of each command (`colmap COMMAND -h`, output
// to `log`) and throws naming every option it lacks, before any work: COLMAP renames
// options between versions (after 3.8, SiftExtraction.* became FeatureExtraction.*), and
// an unknown option would otherwise fail only when its step is reached.
void check_colmap_options(const ColmapOptions& options, const std::vector<ColmapCommand>& commands,
                          const std::filesystem::path& log);

// require_colmap, then check_colmap_options on every command either reconstruction runs
// (help output logged under `workspace`, which is created): for callers with slow work
// before COLMAP starts.
void check_colmap_installation(const ColmapOptions& options, const std::filesystem::path& workspace);

// Runs feature extraction, matching and incremental mapping on the images in
// `images_dir`, with COLMAP's database and raw output in `workspace` (created; a
// database left there by an earlier run is replaced), and writes the reconstruction
// with the most registered images to `out_dir` as a COLMAP text model (atomically: a
// sibling folder renamed into place). COLMAP's output goes to `workspace`/colmap.log.
// Throws when the program is not on PATH, a step fails (with the last line of its log)
// or no reconstruction comes out.
ColmapRunSummary run_colmap_reconstruction(const std::filesystem::path& images_dir,
                                           const std::filesystem::path& workspace,
                                           const std::filesystem::path& out_dir, const ColmapOptions& options,
                                           const ColmapStepCallback& step = {});

// Features and matches computed outside COLMAP (Obscura's own), by image name relative
// to the image folder.
struct ColmapImportedMatches {
  std::map<std::string, std::vector<Keypoint>> keypoints;  // every image of the folder
  std::vector<ColmapPairMatches> pairs;
};

// The same reconstruction from imported features and matches, as hloc reconstructs:
// COLMAP's feature_importer adds the images and their cameras (ImageReader options, EXIF
// focal lengths) with empty feature files, the keypoints and raw matches are written into
// the database directly (colmap_database.h), matches_importer verifies the listed pairs
// geometrically (COLMAP's RANSAC; it keeps matches already in the database) and the
// mapper reconstructs. Same workspace, output and errors as run_colmap_reconstruction.
ColmapRunSummary run_colmap_reconstruction_from_matches(const std::filesystem::path& images_dir,
                                                        const std::filesystem::path& workspace,
                                                        const std::filesystem::path& out_dir,
                                                        const ColmapOptions& options,
                                                        const ColmapImportedMatches& imported,
                                                        const ColmapStepCallback& step = {});

}  // namespace obscura
