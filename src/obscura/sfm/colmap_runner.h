#pragma once

#include <filesystem>
#include <functional>
#include <string>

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
  std::string matcher;
};

// Called with the step about to run: "features", "matching", "mapping".
using ColmapStepCallback = std::function<void(const std::string& step)>;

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

}  // namespace obscura
