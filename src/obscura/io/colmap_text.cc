// COLMAP's text model (cameras.txt, images.txt, points3D.txt): errors name file:line and field.

#include <charconv>
#include <fstream>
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

std::string format_double(double value) { return fmt::format("{}", value); }  // shortest exact

}  // namespace

ColmapModel read_colmap_text(const fs::path& dir) {
  ColmapModel model;
  read_cameras_text(dir / "cameras.txt", &model);
  read_images_text(dir / "images.txt", &model);
  read_points3D_text(dir / "points3D.txt", &model);
  colmap_detail::check_references(model, dir, ".txt");
  return model;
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

}  // namespace obscura
