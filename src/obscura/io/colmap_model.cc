#include "obscura/io/colmap_model.h"

#include <charconv>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>

#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

constexpr uint64_t kInvalidPoint3DId = std::numeric_limits<uint64_t>::max();

// Why an image name cannot be used as a path under the image folder, or empty when it can:
// readers join it to --images, so it must stay inside.
std::string unsafe_image_name(const std::string& name) {
  if (name.empty()) return "is empty";
  const fs::path path(name);
  if (path.is_absolute()) return "is an absolute path; expected a path inside the image folder";
  for (const fs::path& part : path) {
    if (part == "..") return "contains '..'; expected a path inside the image folder";
  }
  return {};
}

// Names seen so far, to refuse a second image of the same name (it would shadow the first).
class ImageNames {
 public:
  // The id of the image that already has `name`, if any.
  std::optional<uint32_t> insert(const std::string& name, uint32_t id) {
    const auto [it, inserted] = ids_.emplace(name, id);
    if (inserted) return std::nullopt;
    return it->second;
  }

 private:
  std::map<std::string, uint32_t> ids_;
};

// ---------------------------------------------------------------- text reading

// Splits one line into whitespace-separated tokens and parses them, reporting the file,
// line and field on failure.
class TextLine {
 public:
  TextLine(const fs::path& file, int line_number, std::string_view text)
      : file_(file), line_number_(line_number), text_(text) {}

  bool at_end() {
    skip_spaces();
    return position_ >= text_.size();
  }

  std::string_view token(std::string_view what) {
    skip_spaces();
    if (position_ >= text_.size()) error(fmt::format("expected {}, found end of line", what));
    const size_t start = position_;
    while (position_ < text_.size() && !is_space(text_[position_])) ++position_;
    return text_.substr(start, position_ - start);
  }

  std::string_view rest(std::string_view what) {
    skip_spaces();
    std::string_view rest = text_.substr(position_);
    while (!rest.empty() && is_space(rest.back())) rest.remove_suffix(1);
    if (rest.empty()) error(fmt::format("expected {}, found end of line", what));
    position_ = text_.size();
    return rest;
  }

  template <typename T>
  T number(std::string_view what) {
    const std::string_view text = token(what);
    T value{};
    const auto [end, status] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (status != std::errc() || end != text.data() + text.size()) {
      error(fmt::format("expected {} (a number), got '{}'", what, text));
    }
    return value;
  }

  [[noreturn]] void error(const std::string& message) const {
    fail("{}:{}: {}", file_.string(), line_number_, message);
  }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }
  void skip_spaces() {
    while (position_ < text_.size() && is_space(text_[position_])) ++position_;
  }

  const fs::path& file_;
  int line_number_;
  std::string_view text_;
  size_t position_ = 0;
};

class TextFile {
 public:
  explicit TextFile(const fs::path& path) : path_(path), in_(path) {
    if (!in_) fail("cannot open {}", path.string());
  }

  // The next line that is neither empty nor a comment.
  bool next_record(std::string* line) {
    while (next_raw(line)) {
      const size_t first = line->find_first_not_of(" \t\r");
      if (first != std::string::npos && (*line)[first] != '#') return true;
    }
    return false;
  }

  // The next line as it is (COLMAP's images.txt has a possibly empty second line).
  bool next_raw(std::string* line) {
    if (!std::getline(in_, *line)) return false;
    ++line_number_;
    return true;
  }

  TextLine parse(const std::string& line) const { return TextLine(path_, line_number_, line); }
  int line_number() const { return line_number_; }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  std::ifstream in_;
  int line_number_ = 0;
};

void read_cameras_text(const fs::path& path, ColmapModel* model) {
  TextFile file(path);
  std::string line;
  while (file.next_record(&line)) {
    TextLine fields = file.parse(line);
    const uint32_t camera_id = fields.number<uint32_t>("CAMERA_ID");
    Camera camera;
    const std::string model_name(fields.token("MODEL"));
    try {
      camera.model = camera_model_from_name(model_name);
    } catch (const Error& e) {
      fields.error(e.what());
    }
    camera.width = fields.number<int>("WIDTH");
    camera.height = fields.number<int>("HEIGHT");
    while (!fields.at_end()) camera.params.push_back(fields.number<double>("camera parameter"));
    try {
      camera.validate();
    } catch (const Error& e) {
      fields.error(e.what());
    }
    if (!model->cameras.emplace(camera_id, std::move(camera)).second) {
      fields.error(fmt::format("duplicate CAMERA_ID {}", camera_id));
    }
  }
}

void read_images_text(const fs::path& path, ColmapModel* model) {
  TextFile file(path);
  std::string line;
  ImageNames names;
  while (file.next_record(&line)) {
    TextLine fields = file.parse(line);
    ColmapImage image;
    image.image_id = fields.number<uint32_t>("IMAGE_ID");
    const double qw = fields.number<double>("QW"), qx = fields.number<double>("QX");
    const double qy = fields.number<double>("QY"), qz = fields.number<double>("QZ");
    const double tx = fields.number<double>("TX"), ty = fields.number<double>("TY");
    const double tz = fields.number<double>("TZ");
    const Eigen::Quaterniond q(qw, qx, qy, qz);
    if (!(std::abs(q.norm() - 1.0) < 1e-3)) {
      fields.error(fmt::format("quaternion QW QX QY QZ must have unit norm, has norm {}", q.norm()));
    }
    // Keep the stored coefficients as read (normalising would break exact round trips).
    image.cam_from_world.rotation = q;
    image.cam_from_world.translation = Eigen::Vector3d(tx, ty, tz);
    image.camera_id = fields.number<uint32_t>("CAMERA_ID");
    image.name = std::string(fields.rest("NAME"));
    if (const std::string why = unsafe_image_name(image.name); !why.empty()) {
      fields.error(fmt::format("image NAME '{}' {}", image.name, why));
    }
    if (const auto other = names.insert(image.name, image.image_id)) {
      fields.error(fmt::format("duplicate image NAME '{}' (IMAGE_ID {} has it too)", image.name, *other));
    }
    if (!model->cameras.count(image.camera_id)) {
      fields.error(fmt::format("CAMERA_ID {} is not in cameras.txt", image.camera_id));
    }

    std::string points_line;
    if (!file.next_raw(&points_line)) {
      fail("{}:{}: expected the POINTS2D line of image {} , found end of file", path.string(),
           file.line_number() + 1, image.image_id);
    }
    TextLine points = file.parse(points_line);
    while (!points.at_end()) {
      ColmapPoint2D point;
      point.xy.x() = points.number<double>("POINTS2D X");
      point.xy.y() = points.number<double>("POINTS2D Y");
      point.point3D_id = points.number<int64_t>("POINTS2D POINT3D_ID");
      if (point.point3D_id < -1) points.error("POINT3D_ID must be -1 or a point id");
      image.points2D.push_back(point);
    }
    const uint32_t id = image.image_id;
    if (!model->images.emplace(id, std::move(image)).second) {
      fields.error(fmt::format("duplicate IMAGE_ID {}", id));
    }
  }
}

void read_points3D_text(const fs::path& path, ColmapModel* model) {
  TextFile file(path);
  std::string line;
  while (file.next_record(&line)) {
    TextLine fields = file.parse(line);
    const uint64_t id = fields.number<uint64_t>("POINT3D_ID");
    ColmapPoint3D point;
    point.xyz.x() = fields.number<double>("X");
    point.xyz.y() = fields.number<double>("Y");
    point.xyz.z() = fields.number<double>("Z");
    for (int c = 0; c < 3; ++c) {
      const int value = fields.number<int>("R G B");
      if (value < 0 || value > 255) fields.error(fmt::format("colour component {} outside 0..255", value));
      point.rgb[c] = static_cast<uint8_t>(value);
    }
    point.error = fields.number<double>("ERROR");
    while (!fields.at_end()) {
      ColmapTrackElement element;
      element.image_id = fields.number<uint32_t>("TRACK IMAGE_ID");
      element.point2D_idx = fields.number<uint32_t>("TRACK POINT2D_IDX");
      point.track.push_back(element);
    }
    if (!model->points3D.emplace(id, std::move(point)).second) {
      fields.error(fmt::format("duplicate POINT3D_ID {}", id));
    }
  }
}

// ---------------------------------------------------------------- binary reading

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

// Tracks must point at existing images and observations; observations at existing points.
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

// ---------------------------------------------------------------- writing

std::string format_double(double value) { return fmt::format("{}", value); }  // shortest exact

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

const ColmapImage* ColmapModel::find_image(const std::string& name) const {
  for (const auto& [id, image] : images) {
    if (image.name == name) return &image;
  }
  return nullptr;
}

ColmapModel read_colmap_text(const fs::path& dir) {
  ColmapModel model;
  read_cameras_text(dir / "cameras.txt", &model);
  read_images_text(dir / "images.txt", &model);
  read_points3D_text(dir / "points3D.txt", &model);
  check_references(model, dir, ".txt");
  return model;
}

ColmapModel read_colmap_binary(const fs::path& dir) {
  ColmapModel model;
  read_cameras_binary(dir / "cameras.bin", &model);
  read_images_binary(dir / "images.bin", &model);
  read_points3D_binary(dir / "points3D.bin", &model);
  check_references(model, dir, ".bin");
  return model;
}

ColmapModel read_colmap_model(const fs::path& dir) {
  if (!fs::is_directory(dir)) fail("COLMAP model folder {} does not exist", dir.string());
  if (fs::exists(dir / "cameras.bin")) return read_colmap_binary(dir);
  if (fs::exists(dir / "cameras.txt")) return read_colmap_text(dir);
  fail("{} holds no COLMAP model (expected cameras.bin/images.bin/points3D.bin or the .txt files)", dir.string());
}

void write_colmap_text(const ColmapModel& model, const fs::path& dir) {
  fs::create_directories(dir);
  std::string cameras = fmt::format(
      "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
      "# Number of cameras: {}\n",
      model.cameras.size());
  for (const auto& [id, camera] : model.cameras) {
    cameras += fmt::format("{} {} {} {}", id, camera_model_name(camera.model), camera.width, camera.height);
    for (double p : camera.params) cameras += fmt::format(" {}", p);
    cameras += "\n";
  }
  write_file_atomic(dir / "cameras.txt", cameras);

  std::string images = fmt::format(
      "# Image list with two lines of data per image:\n"
      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n# Number of images: {}\n",
      model.images.size());
  for (const auto& [id, image] : model.images) {
    const Eigen::Quaterniond& q = image.cam_from_world.rotation;
    const Eigen::Vector3d& t = image.cam_from_world.translation;
    images += fmt::format("{} {} {} {} {} {} {} {} {} {}\n", id, format_double(q.w()), format_double(q.x()),
                          format_double(q.y()), format_double(q.z()), format_double(t.x()), format_double(t.y()),
                          format_double(t.z()), image.camera_id, image.name);
    std::string points;
    for (const ColmapPoint2D& point : image.points2D) {
      if (!points.empty()) points += ' ';
      points += fmt::format("{} {} {}", format_double(point.xy.x()), format_double(point.xy.y()), point.point3D_id);
    }
    images += points + "\n";
  }
  write_file_atomic(dir / "images.txt", images);

  std::string points3D = fmt::format(
      "# 3D point list with one line of data per point:\n"
      "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n# Number of points: {}\n",
      model.points3D.size());
  for (const auto& [id, point] : model.points3D) {
    points3D += fmt::format("{} {} {} {} {} {} {} {}", id, format_double(point.xyz.x()), format_double(point.xyz.y()),
                            format_double(point.xyz.z()), point.rgb[0], point.rgb[1], point.rgb[2],
                            format_double(point.error));
    for (const ColmapTrackElement& element : point.track) {
      points3D += fmt::format(" {} {}", element.image_id, element.point2D_idx);
    }
    points3D += "\n";
  }
  write_file_atomic(dir / "points3D.txt", points3D);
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
