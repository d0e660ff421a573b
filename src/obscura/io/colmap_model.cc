#include "obscura/io/colmap_model.h"

#include "obscura/io/colmap_model_checks.h"
#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;

namespace colmap_detail {

std::string unsafe_image_name(const std::string& name) {
  if (name.empty()) return "is empty";
  const fs::path path(name);
  if (path.is_absolute()) return "is an absolute path; expected a path inside the image folder";
  for (const fs::path& part : path) {
    if (part == "..") return "contains '..'; expected a path inside the image folder";
  }
  return {};
}

void check_references(const ColmapModel& model, const fs::path& dir, std::string_view extension) {
  for (const auto& [point_id, point] : model.points3D) {
    for (const ColmapTrackElement& element : point.track) {
      const auto image = model.images.find(element.image_id);
      if (image == model.images.end()) {
        fail("{}: point {} has a track element in image {}, which is not in images{}",
             (dir / fmt::format("points3D{}", extension)).string(), point_id, element.image_id, extension);
      }
      if (element.point2D_idx >= image->second.points2D.size()) {
        fail("{}: point {} refers to observation {} of image {}, which has only {}",
             (dir / fmt::format("points3D{}", extension)).string(), point_id, element.point2D_idx,
             element.image_id, image->second.points2D.size());
      }
    }
  }
  if (model.points3D.empty()) return;  // models without points may keep dangling ids
  for (const auto& [image_id, image] : model.images) {
    for (const ColmapPoint2D& point : image.points2D) {
      if (point.point3D_id >= 0 && !model.points3D.count(static_cast<uint64_t>(point.point3D_id))) {
        fail("{}: image {} observes point {}, which is not in points3D{}",
             (dir / fmt::format("images{}", extension)).string(), image_id, point.point3D_id, extension);
      }
    }
  }
}

}  // namespace colmap_detail

const ColmapImage* ColmapModel::find_image(const std::string& name) const {
  for (const auto& [id, image] : images) {
    if (image.name == name) return &image;
  }
  return nullptr;
}

ColmapModel read_colmap_model(const fs::path& dir) {
  if (!fs::is_directory(dir)) fail("COLMAP model folder {} does not exist", dir.string());
  if (fs::exists(dir / "cameras.bin")) return read_colmap_binary(dir);
  if (fs::exists(dir / "cameras.txt")) return read_colmap_text(dir);
  fail("{} holds no COLMAP model (expected cameras.bin/images.bin/points3D.bin or the .txt files)", dir.string());
}

}  // namespace obscura
