#include "obscura/io/pose_file.h"

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

TEST(PoseFile, RoundTripsHlocResults) {
  const auto path = testing::temp_dir("poses") / "results.txt";
  const Rigid3d pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())),
                     Eigen::Vector3d(0.1, -2.5, 3.25));
  write_pose_file(path, {{"query/0004.jpg", pose}});
  const auto poses = read_pose_file(path);
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_EQ(poses[0].name, "query/0004.jpg");
  EXPECT_EQ(poses[0].cam_from_world.translation, pose.translation);
  EXPECT_LT(rotation_distance_deg(poses[0].cam_from_world, pose), 1e-9);
}

TEST(PoseFile, MalformedLinesNameFileAndLine) {
  const auto path = testing::temp_dir("poses_bad") / "results.txt";
  write_file_atomic(path, "# header\na.jpg 1 0 0 0 0 0 0\nb.jpg 1 0 0\n");
  try {
    read_pose_file(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("results.txt:3"), std::string::npos) << e.what();
  }
}

// hloc's results format is "name qw qx qy qz tx ty tz": the pose is the last seven fields,
// so a file name with spaces reads back as written (it did not before: `eval merge` failed).
TEST(PoseFile, NamesWithSpacesRoundTrip) {
  const auto path = testing::temp_dir("poses_spaces") / "results.txt";
  const Rigid3d pose(Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5), Eigen::Vector3d(1, -2, 3.25));
  write_pose_file(path, {{"a b.jpg", pose}, {"dir with  two spaces/c d.png", pose}});
  const std::vector<NamedPose> poses = read_pose_file(path);
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].name, "a b.jpg");
  EXPECT_EQ(poses[1].name, "dir with  two spaces/c d.png");
  EXPECT_EQ(poses[1].cam_from_world.translation, pose.translation);
  // A name that would not come back as itself is refused when writing, naming it.
  try {
    write_pose_file(path, {{"line\nbreak.jpg", pose}});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be written as one results line"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace obscura
