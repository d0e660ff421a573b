#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/map/map_builder.h"

namespace obscura::testing {

// fountain-P11 at a quarter of its size (384x256), so maps build and queries localize in
// well under a second each: references 0002-0004 and 0006-0007; 0001, 0005 and 0008 are
// left out as queries.
struct SmallFountain {
  std::filesystem::path images_dir;  // downscaled photos (PNG, named as in the model)
  std::filesystem::path model_dir;   // COLMAP text model of every image, cameras scaled
  std::vector<std::string> references, queries;

  Camera camera(const std::string& name) const;
  Rigid3d cam_from_world(const std::string& name) const;
  std::filesystem::path image(const std::string& name) const { return images_dir / name; }
  // The map of the references obfuscated with `scheme` (e.g. "canny"), built on first use
  // by this test executable (SIFT features, VLAD on the original photos with 16 clusters).
  std::filesystem::path map(const std::string& scheme) const;
  // The settings map() builds with, for tests that build a variant of it.
  MapBuildOptions map_options(const std::string& scheme) const;
};

// Empty images_dir when the shared data are absent.
const SmallFountain& small_fountain();

}  // namespace obscura::testing
