#include "obscura/testing/scenes.h"

#include <set>

#include <opencv2/imgproc.hpp>

#include "obscura/io/colmap_model.h"
#include "obscura/io/image_codec.h"
#include "obscura/testing/testing.h"

namespace obscura::testing {

void write_model_subset(const std::filesystem::path& model_dir, const std::vector<std::string>& names,
                        const std::filesystem::path& out_dir) {
  const ColmapModel model = read_colmap_model(model_dir);
  const std::set<std::string> wanted(names.begin(), names.end());
  ColmapModel subset;
  for (const auto& [id, image] : model.images) {
    if (!wanted.count(image.name)) continue;
    ColmapImage copy = image;
    copy.points2D.clear();  // the subset keeps no 3D points
    subset.images[id] = copy;
    subset.cameras[image.camera_id] = model.cameras.at(image.camera_id);
  }
  write_colmap_text(subset, out_dir);
}

std::filesystem::path fountain_dir() {
  const std::filesystem::path data = shared_data_dir();
  return data.empty() ? data : data / "strecha/fountain-P11";
}

SmallFaceScene small_face_scene() {
  const std::filesystem::path person_photo = "/usr/share/darknet/data/person.jpg";
  if (shared_data_dir().empty() || !std::filesystem::exists(person_photo)) return {};
  SmallFaceScene scene;
  cv::resize(read_image(shared_data_dir() / "lund/images/01.jpg"), scene.image, cv::Size(4000, 3000));
  cv::Mat person;
  cv::resize(read_image(person_photo), person, cv::Size(), 2.0, 2.0, cv::INTER_CUBIC);
  const cv::Point origin(2400, 1800);
  person.copyTo(scene.image(cv::Rect(origin, person.size())));
  scene.face = cv::Rect2f(origin.x + 440.0f, origin.y + 206.0f, 46, 48);
  return scene;
}

}  // namespace obscura::testing
