#include "obscura/io/pose_file.h"

#include <charconv>
#include <fstream>
#include <string_view>
#include <sstream>

#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {

std::string format_pose_line(const NamedPose& pose) {
  const Eigen::Quaterniond& q = pose.cam_from_world.rotation;
  const Eigen::Vector3d& t = pose.cam_from_world.translation;
  return fmt::format("{} {} {} {} {} {} {} {}", pose.name, q.w(), q.x(), q.y(), q.z(), t.x(), t.y(), t.z());
}

std::vector<NamedPose> read_pose_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail("cannot open pose file {}", path.string());
  std::vector<NamedPose> poses;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    // The pose is the last seven fields; the name is everything before them, so a file
    // name with spaces ("a b.jpg") reads back as written.
    std::string_view rest(line);
    while (!rest.empty() && (rest.back() == ' ' || rest.back() == '\t' || rest.back() == '\r')) rest.remove_suffix(1);
    double values[7];
    bool parsed = true;
    for (int i = 6; i >= 0 && parsed; --i) {
      const size_t space = rest.find_last_of(" \t");
      if (space == std::string_view::npos) {
        parsed = false;
        break;
      }
      const std::string_view field = rest.substr(space + 1);
      const auto [end, status] = std::from_chars(field.data(), field.data() + field.size(), values[i]);
      parsed = status == std::errc() && end == field.data() + field.size();
      rest = rest.substr(0, space);
      while (!rest.empty() && (rest.back() == ' ' || rest.back() == '\t')) rest.remove_suffix(1);
    }
    const size_t name_start = rest.find_first_not_of(" \t");
    if (!parsed || name_start == std::string_view::npos) {
      fail("{}:{}: expected 'name qw qx qy qz tx ty tz'", path.string(), line_number);
    }
    NamedPose pose;
    pose.name = std::string(rest.substr(name_start));
    const Eigen::Quaterniond rotation(values[0], values[1], values[2], values[3]);
    if (!(std::abs(rotation.norm() - 1.0) < 1e-3)) {
      fail("{}:{}: quaternion must have unit norm, has {}", path.string(), line_number, rotation.norm());
    }
    pose.cam_from_world = Rigid3d(rotation, Eigen::Vector3d(values[4], values[5], values[6]));
    poses.push_back(std::move(pose));
  }
  return poses;
}

void write_pose_file(const std::filesystem::path& path, const std::vector<NamedPose>& poses) {
  std::string text;
  for (const NamedPose& pose : poses) {
    // One line per pose, the name first: a name that breaks the line or starts or ends
    // with a space would not read back as itself.
    const bool unreadable = pose.name.empty() || pose.name.find_first_of("\n\r") != std::string::npos ||
                            pose.name.front() == ' ' || pose.name.front() == '\t' || pose.name.front() == '#' ||
                            pose.name.back() == ' ' || pose.name.back() == '\t';
    if (unreadable) fail("{}: image name '{}' cannot be written as one results line", path.string(), pose.name);
    text += format_pose_line(pose) + "\n";
  }
  write_file_atomic(path, text);
}

}  // namespace obscura
