#include "obscura/testing/small_maps.h"

#include <cctype>
#include <map>
#include <mutex>

#include <opencv2/imgproc.hpp>

#include "obscura/io/colmap_model.h"
#include "obscura/io/image_codec.h"
#include "obscura/testing/scenes.h"
#include "obscura/testing/testing.h"

namespace obscura::testing {
namespace fs = std::filesystem;
namespace {

constexpr double kScale = 0.25;

SmallFountain make_small_fountain() {
  SmallFountain scene;
  scene.references = {"0002.jpg", "0003.jpg", "0004.jpg", "0006.jpg", "0007.jpg"};
  scene.queries = {"0005.jpg", "0001.jpg", "0008.jpg"};
  if (shared_data_dir().empty()) return scene;
  std::vector<std::string> names = scene.references;
  names.insert(names.end(), scene.queries.begin(), scene.queries.end());
  const fs::path dir = shared_fixture_dir("small-fountain", [&](const fs::path& out) {
    write_model_subset(fountain_dir() / "sparse", names, out / "model");
    ColmapModel model = read_colmap_model(out / "model");
    for (auto& [id, camera] : model.cameras) camera = camera.scaled(kScale);
    write_colmap_text(model, out / "model");
    fs::create_directories(out / "images");
    for (const std::string& name : names) {
      cv::Mat image = read_image(fountain_dir() / "images" / name);
      cv::resize(image, image, {}, kScale, kScale, cv::INTER_AREA);
      write_image(out / "images" / name, image, ImageFormat::png);
    }
  });
  scene.images_dir = dir / "images";
  scene.model_dir = dir / "model";
  return scene;
}

}  // namespace

Camera SmallFountain::camera(const std::string& name) const {
  const ColmapModel model = read_colmap_model(model_dir);
  return model.camera_of(*model.find_image(name));
}

Rigid3d SmallFountain::cam_from_world(const std::string& name) const {
  return read_colmap_model(model_dir).find_image(name)->cam_from_world;
}

fs::path SmallFountain::map(const std::string& scheme) const {
  static std::mutex mutex;
  static std::map<std::string, fs::path> built;
  const std::lock_guard lock(mutex);
  const auto it = built.find(scheme);
  if (it != built.end()) return it->second;
  std::string file = scheme;
  for (char& c : file) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  const fs::path dir = shared_fixture_dir("small-fountain-map-" + file,
                                          [&](const fs::path& out) { build_map(map_options(scheme), out / "map.obscura"); });
  return built[scheme] = dir / "map.obscura";
}

MapBuildOptions SmallFountain::map_options(const std::string& scheme) const {
  MapBuildOptions options;
  options.images_dir = images_dir;
  options.model_dir = model_dir;
  options.obfuscation = ObfuscationScheme::parse(scheme);
  options.features.params = Params::parse({"max_keypoints=4000"});
  options.retrieval.params = Params::parse({"clusters=16"});
  options.models_dir = shared_models_dir();
  options.exclude = queries;
  return options;
}

const SmallFountain& small_fountain() {
  static const SmallFountain scene = make_small_fountain();
  return scene;
}

}  // namespace obscura::testing
