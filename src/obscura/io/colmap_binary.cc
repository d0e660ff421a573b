// COLMAP's binary model (cameras.bin, images.bin, points3D.bin): errors name file and byte
// offset; counts and dimensions are checked before they size anything.

#include <cstring>
#include <limits>
#include <string_view>

#include "obscura/io/colmap_model.h"
#include "obscura/io/colmap_model_checks.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

using colmap_detail::ImageNames;
using colmap_detail::unsafe_image_name;

constexpr uint64_t kInvalidPoint3DId = std::numeric_limits<uint64_t>::max();

class BinaryReader {
 public:
  explicit BinaryReader(const fs::path& path) : path_(path), bytes_(read_file(path)) {}

  template <typename T>
  T read(std::string_view what) {
    T value;
    require(sizeof(T), what);
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }

  std::string read_string(std::string_view what) {
    const size_t end = bytes_.find('\0', offset_);
    if (end == std::string::npos) error(fmt::format("expected {} (a NUL-terminated string), found end of file", what));
    std::string value = bytes_.substr(offset_, end - offset_);
    offset_ = end + 1;
    return value;
  }

  // A count of records of at least `record_size` bytes each, checked against the bytes
  // left so that a corrupt count cannot make the reader allocate without bound.
  uint64_t read_count(std::string_view what, size_t record_size) {
    const size_t at = offset_;
    const uint64_t count = read<uint64_t>(what);
    if (record_size > 0 && count > (bytes_.size() - offset_) / record_size) {
      fail("{}: byte {}: {} is {}, more than the file can hold", path_.string(), at, what, count);
    }
    return count;
  }

  // An image dimension stored as uint64: refused, not narrowed, when it does not fit an int.
  int read_dimension(std::string_view what) {
    const size_t at = offset_;
    const uint64_t value = read<uint64_t>(what);
    if (value > static_cast<uint64_t>(std::numeric_limits<int>::max())) {
      fail("{}: byte {}: {} is {}, expected at most {}", path_.string(), at, what, value,
           std::numeric_limits<int>::max());
    }
    return static_cast<int>(value);
  }

  bool at_end() const { return offset_ == bytes_.size(); }
  size_t offset() const { return offset_; }

  [[noreturn]] void error(const std::string& message) const {
    fail("{}: byte {}: {}", path_.string(), offset_, message);
  }

 private:
  void require(size_t size, std::string_view what) {
    if (bytes_.size() - offset_ < size) error(fmt::format("expected {}, found end of file", what));
  }

  fs::path path_;
  std::string bytes_;
  size_t offset_ = 0;
};

void read_cameras_binary(const fs::path& path, ColmapModel* model) {
  BinaryReader in(path);
  const uint64_t count = in.read_count("number of cameras", 24);
  for (uint64_t i = 0; i < count; ++i) {
    const uint32_t camera_id = in.read<uint32_t>("camera_id");
    const int32_t model_id = in.read<int32_t>("model_id");
    const std::optional<CameraModel> camera_model = camera_model_from_id(model_id);
    if (!camera_model) in.error(fmt::format("unsupported camera model id {} (supported: 0-4)", model_id));
    Camera camera;
    camera.model = *camera_model;
    camera.width = in.read_dimension("width");
    camera.height = in.read_dimension("height");
    for (int p = 0; p < camera_model_num_params(camera.model); ++p) camera.params.push_back(in.read<double>("params"));
    try {
      camera.validate();
    } catch (const Error& e) {
      in.error(e.what());
    }
    if (!model->cameras.emplace(camera_id, std::move(camera)).second) {
      in.error(fmt::format("duplicate camera_id {}", camera_id));
    }
  }
  if (!in.at_end()) in.error("unexpected bytes after the last camera");
}

void read_images_binary(const fs::path& path, ColmapModel* model) {
  BinaryReader in(path);
  ImageNames names;
  const uint64_t count = in.read_count("number of images", 64);
  for (uint64_t i = 0; i < count; ++i) {
    ColmapImage image;
    image.image_id = in.read<uint32_t>("image_id");
    double q[4], t[3];
    for (double& value : q) value = in.read<double>("qvec");
    for (double& value : t) value = in.read<double>("tvec");
    image.cam_from_world.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    image.cam_from_world.translation = Eigen::Vector3d(t[0], t[1], t[2]);
    if (!(std::abs(image.cam_from_world.rotation.norm() - 1.0) < 1e-3)) in.error("quaternion must have unit norm");
    image.camera_id = in.read<uint32_t>("camera_id");
    if (!model->cameras.count(image.camera_id)) {
      in.error(fmt::format("camera_id {} of image {} is not in cameras.bin", image.camera_id, image.image_id));
    }
    image.name = in.read_string("image name");
    if (const std::string why = unsafe_image_name(image.name); !why.empty()) {
      in.error(fmt::format("image name '{}' {}", image.name, why));
    }
    if (const auto other = names.insert(image.name, image.image_id)) {
      in.error(fmt::format("duplicate image name '{}' (image_id {} has it too)", image.name, *other));
    }
    const uint64_t num_points = in.read_count("number of 2D points", 24);
    image.points2D.resize(num_points);
    for (ColmapPoint2D& point : image.points2D) {
      point.xy.x() = in.read<double>("point x");
      point.xy.y() = in.read<double>("point y");
      const uint64_t id = in.read<uint64_t>("point3D_id");
      point.point3D_id = id == kInvalidPoint3DId ? -1 : static_cast<int64_t>(id);
    }
    const uint32_t id = image.image_id;
    if (!model->images.emplace(id, std::move(image)).second) in.error(fmt::format("duplicate image_id {}", id));
  }
  if (!in.at_end()) in.error("unexpected bytes after the last image");
}

void read_points3D_binary(const fs::path& path, ColmapModel* model) {
  BinaryReader in(path);
  const uint64_t count = in.read_count("number of points", 51);
  for (uint64_t i = 0; i < count; ++i) {
    const uint64_t id = in.read<uint64_t>("point3D_id");
    ColmapPoint3D point;
    for (int c = 0; c < 3; ++c) point.xyz[c] = in.read<double>("xyz");
    for (int c = 0; c < 3; ++c) point.rgb[c] = in.read<uint8_t>("rgb");
    point.error = in.read<double>("error");
    point.track.resize(in.read_count("track length", 8));
    for (ColmapTrackElement& element : point.track) {
      element.image_id = in.read<uint32_t>("track image_id");
      element.point2D_idx = in.read<uint32_t>("track point2D_idx");
    }
    if (!model->points3D.emplace(id, std::move(point)).second) in.error(fmt::format("duplicate point3D_id {}", id));
  }
  if (!in.at_end()) in.error("unexpected bytes after the last point");
}

class BinaryWriter {
 public:
  template <typename T>
  void write(T value) {
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void write_string(const std::string& text) {
    bytes_.append(text);
    bytes_.push_back('\0');
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

}  // namespace

ColmapModel read_colmap_binary(const fs::path& dir) {
  ColmapModel model;
  read_cameras_binary(dir / "cameras.bin", &model);
  read_images_binary(dir / "images.bin", &model);
  read_points3D_binary(dir / "points3D.bin", &model);
  colmap_detail::check_references(model, dir, ".bin");
  return model;
}

void write_colmap_binary(const ColmapModel& model, const fs::path& dir) {
  fs::create_directories(dir);
  BinaryWriter cameras;
  cameras.write<uint64_t>(model.cameras.size());
  for (const auto& [id, camera] : model.cameras) {
    cameras.write<uint32_t>(id);
    cameras.write<int32_t>(static_cast<int32_t>(camera.model));
    cameras.write<uint64_t>(static_cast<uint64_t>(camera.width));
    cameras.write<uint64_t>(static_cast<uint64_t>(camera.height));
    for (double p : camera.params) cameras.write<double>(p);
  }
  write_file_atomic(dir / "cameras.bin", cameras.bytes());

  BinaryWriter images;
  images.write<uint64_t>(model.images.size());
  for (const auto& [id, image] : model.images) {
    images.write<uint32_t>(id);
    const Eigen::Quaterniond& q = image.cam_from_world.rotation;
    for (double value : {q.w(), q.x(), q.y(), q.z()}) images.write<double>(value);
    for (int c = 0; c < 3; ++c) images.write<double>(image.cam_from_world.translation[c]);
    images.write<uint32_t>(image.camera_id);
    images.write_string(image.name);
    images.write<uint64_t>(image.points2D.size());
    for (const ColmapPoint2D& point : image.points2D) {
      images.write<double>(point.xy.x());
      images.write<double>(point.xy.y());
      images.write<uint64_t>(point.point3D_id < 0 ? kInvalidPoint3DId : static_cast<uint64_t>(point.point3D_id));
    }
  }
  write_file_atomic(dir / "images.bin", images.bytes());

  BinaryWriter points;
  points.write<uint64_t>(model.points3D.size());
  for (const auto& [id, point] : model.points3D) {
    points.write<uint64_t>(id);
    for (int c = 0; c < 3; ++c) points.write<double>(point.xyz[c]);
    for (int c = 0; c < 3; ++c) points.write<uint8_t>(point.rgb[c]);
    points.write<double>(point.error);
    points.write<uint64_t>(point.track.size());
    for (const ColmapTrackElement& element : point.track) {
      points.write<uint32_t>(element.image_id);
      points.write<uint32_t>(element.point2D_idx);
    }
  }
  write_file_atomic(dir / "points3D.bin", points.bytes());
}

}  // namespace obscura
