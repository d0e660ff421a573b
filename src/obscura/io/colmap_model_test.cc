#include "obscura/io/colmap_model.h"

#include <cstring>

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

std::vector<fs::path> shared_models() {
  const fs::path data = testing::shared_data_dir();
  return {data / "strecha/fountain-P11/sparse", data / "strecha/herzjesu-P25/sparse", data / "lund/sparse"};
}

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

void expect_same(const ColmapModel& a, const ColmapModel& b) {
  ASSERT_EQ(a.cameras, b.cameras);
  ASSERT_EQ(a.images.size(), b.images.size());
  for (const auto& [id, image] : a.images) {
    const ColmapImage& other = b.images.at(id);
    EXPECT_EQ(image.name, other.name);
    EXPECT_EQ(image.camera_id, other.camera_id);
    EXPECT_EQ(image.cam_from_world.rotation.coeffs(), other.cam_from_world.rotation.coeffs());
    EXPECT_EQ(image.cam_from_world.translation, other.cam_from_world.translation);
    ASSERT_EQ(image.points2D.size(), other.points2D.size());
    for (size_t i = 0; i < image.points2D.size(); ++i) {
      EXPECT_EQ(image.points2D[i].xy, other.points2D[i].xy);
      EXPECT_EQ(image.points2D[i].point3D_id, other.points2D[i].point3D_id);
    }
  }
  ASSERT_EQ(a.points3D.size(), b.points3D.size());
  for (const auto& [id, point] : a.points3D) {
    const ColmapPoint3D& other = b.points3D.at(id);
    EXPECT_EQ(point.xyz, other.xyz);
    EXPECT_EQ(point.rgb, other.rgb);
    EXPECT_EQ(point.error, other.error);
    ASSERT_EQ(point.track.size(), other.track.size());
  }
}

TEST(ColmapModel, ReadsEverySharedModel) {
  OBSCURA_REQUIRE_DATA();
  const std::vector<fs::path> dirs = shared_models();
  const ColmapModel fountain = read_colmap_model(dirs[0]);
  EXPECT_EQ(fountain.images.size(), 11u);
  ASSERT_NE(fountain.find_image("0004.jpg"), nullptr);
  EXPECT_EQ(fountain.camera_of(*fountain.find_image("0004.jpg")).model, CameraModel::kPinhole);
  EXPECT_EQ(read_colmap_model(dirs[1]).images.size(), 25u);
  const ColmapModel lund = read_colmap_model(dirs[2]);
  EXPECT_EQ(lund.images.size(), 29u);
  EXPECT_EQ(lund.points3D.size(), 1863u);
  EXPECT_EQ(lund.cameras.at(1).model, CameraModel::kSimpleRadial);
  // Tracks and observations agree.
  for (const auto& [id, point] : lund.points3D) {
    for (const ColmapTrackElement& element : point.track) {
      EXPECT_EQ(lund.images.at(element.image_id).points2D[element.point2D_idx].point3D_id, static_cast<int64_t>(id));
    }
  }
}

TEST(ColmapModel, TextBinaryTextRoundTripsExactly) {
  OBSCURA_REQUIRE_DATA();
  for (const fs::path& dir : shared_models()) {
    const ColmapModel original = read_colmap_text(dir);
    const fs::path out = testing::temp_dir("colmap_roundtrip");
    write_colmap_binary(original, out / "bin");
    const ColmapModel from_binary = read_colmap_binary(out / "bin");
    expect_same(original, from_binary);
    write_colmap_text(original, out / "a");
    write_colmap_text(from_binary, out / "b");
    for (const char* file : {"cameras.txt", "images.txt", "points3D.txt"}) {
      EXPECT_EQ(read_file(out / "a" / file), read_file(out / "b" / file)) << dir << " " << file;
    }
    expect_same(original, read_colmap_text(out / "b"));
  }
}

TEST(ColmapModel, EveryColmapCameraModelRoundTripsInTextAndBinary) {
  ColmapModel model;
  const std::vector<Camera> cameras = {
      Camera(CameraModel::kOpenCVFisheye, 1280, 1024, {700, 702, 640, 512, 0.05, -0.01, 0.002, -0.0005}),
      Camera(CameraModel::kFullOpenCV, 1600, 1200, {1200, 1190, 801, 599, -0.2, 0.05, 0.001, -0.0015, 0.01, 0.02, 0.001, 0.002}),
      Camera(CameraModel::kFov, 1280, 1024, {700, 700, 640, 512, 0.9}),
      Camera(CameraModel::kSimpleRadialFisheye, 1280, 1024, {700, 640, 512, 0.03}),
      Camera(CameraModel::kRadialFisheye, 1280, 1024, {700, 640, 512, 0.03, -0.005}),
      Camera(CameraModel::kThinPrismFisheye, 1280, 1024,
             {700, 702, 640, 512, 0.03, -0.005, 0.001, -0.001, 0.001, 0.0001, 0.0005, -0.0004}),
  };
  for (size_t i = 0; i < cameras.size(); ++i) model.cameras[static_cast<uint32_t>(i + 1)] = cameras[i];
  const fs::path out = testing::temp_dir("colmap_camera_models");
  write_colmap_text(model, out / "text");
  write_colmap_binary(model, out / "binary");
  for (const ColmapModel& read : {read_colmap_text(out / "text"), read_colmap_binary(out / "binary")}) {
    ASSERT_EQ(read.cameras.size(), cameras.size());
    for (size_t i = 0; i < cameras.size(); ++i) EXPECT_EQ(read.cameras.at(static_cast<uint32_t>(i + 1)), cameras[i]);
  }
  EXPECT_NE(read_file(out / "text" / "cameras.txt").find("6 THIN_PRISM_FISHEYE 1280 1024 700 702"), std::string::npos);
}

TEST(ColmapModel, MalformedTextNamesFileLineAndField) {
  const fs::path dir = testing::temp_dir("colmap_malformed");
  write_file_atomic(dir / "cameras.txt", "# comment\n1 PINHOLE 100 100 50 50 50 50\n2 PINHOLE 100 abc 1 1 1 1\n");
  write_file_atomic(dir / "images.txt", "");
  write_file_atomic(dir / "points3D.txt", "");
  std::string message = error_of([&] { read_colmap_model(dir); });
  EXPECT_NE(message.find("cameras.txt:3: expected HEIGHT (a number), got 'abc'"), std::string::npos) << message;

  write_file_atomic(dir / "cameras.txt", "1 PINHOLE 100 100 50 50 50 50\n");
  write_file_atomic(dir / "images.txt", "1 1 0 0 0 0 0 0 7 a.jpg\n\n");
  message = error_of([&] { read_colmap_model(dir); });
  EXPECT_NE(message.find("images.txt:1: CAMERA_ID 7 is not in cameras.txt"), std::string::npos) << message;

  write_file_atomic(dir / "images.txt", "1 1 0 0 0 0 0 0 1 a.jpg\n10 20\n");
  message = error_of([&] { read_colmap_model(dir); });
  EXPECT_NE(message.find("images.txt:2: expected POINTS2D POINT3D_ID"), std::string::npos) << message;

  write_file_atomic(dir / "images.txt", "1 2 0 0 0 0 0 0 1 a.jpg\n\n");
  message = error_of([&] { read_colmap_model(dir); });
  EXPECT_NE(message.find("unit norm"), std::string::npos) << message;

  write_file_atomic(dir / "images.txt", "1 1 0 0 0 0 0 0 1 a.jpg\n5 5 -1\n");
  write_file_atomic(dir / "points3D.txt", "4 1 2 3 300 0 0 0.5 1 0\n");
  message = error_of([&] { read_colmap_model(dir); });
  EXPECT_NE(message.find("points3D.txt:1: colour component 300"), std::string::npos) << message;

  write_file_atomic(dir / "points3D.txt", "4 1 2 3 30 0 0 0.5 1 3\n");
  message = error_of([&] { read_colmap_model(dir); });
  EXPECT_NE(message.find("refers to observation 3 of image 1"), std::string::npos) << message;

  message = error_of([&] { read_colmap_model(dir / "absent"); });
  EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
}

TEST(ColmapModel, CorruptBinaryNamesFileAndByteOffset) {
  const fs::path dir = testing::temp_dir("colmap_binary_corrupt");
  ColmapModel model;
  model.cameras[1] = Camera(CameraModel::kSimpleRadial, 640, 480, {500, 320, 240, 0.01});
  ColmapImage image;
  image.image_id = 3;
  image.camera_id = 1;
  image.name = "x.png";
  image.points2D.push_back({Eigen::Vector2d(1, 2), -1});
  model.images[3] = image;
  write_colmap_binary(model, dir);
  expect_same(model, read_colmap_binary(dir));

  const std::string images = read_file(dir / "images.bin");
  write_file_atomic(dir / "images.bin", images.substr(0, images.size() - 4));
  std::string message = error_of([&] { read_colmap_binary(dir); });
  EXPECT_NE(message.find("images.bin: byte"), std::string::npos) << message;

  // A count that claims far more records than the file holds is refused, not allocated.
  std::string huge = images;
  const uint64_t count = uint64_t{1} << 60;
  std::memcpy(huge.data(), &count, sizeof(count));
  write_file_atomic(dir / "images.bin", huge);
  message = error_of([&] { read_colmap_binary(dir); });
  EXPECT_NE(message.find("more than the file can hold"), std::string::npos) << message;
}

}  // namespace
}  // namespace obscura
