// Model contents a hostile or careless writer can produce: names that escape the image
// folder or repeat, and binary dimensions that do not fit an int.

#include <cstring>

#include <gtest/gtest.h>

#include "obscura/io/colmap_model.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using testing::error_of;

ColmapModel two_image_model(const std::string& first, const std::string& second) {
  ColmapModel model;
  model.cameras[1] = Camera(CameraModel::kSimplePinhole, 640, 480, {500, 320, 240});
  for (const auto& [id, name] : {std::pair<uint32_t, std::string>{1, first}, {2, second}}) {
    ColmapImage image;
    image.image_id = id;
    image.camera_id = 1;
    image.name = name;
    model.images[id] = image;
  }
  return model;
}

TEST(ColmapModelNames, DuplicateImageNameIsAnErrorNamingTheLine) {
  const fs::path dir = testing::temp_dir("colmap_duplicate_name");
  write_colmap_text(two_image_model("a.jpg", "a.jpg"), dir / "text");
  std::string message = error_of([&] { read_colmap_text(dir / "text"); });
  // images.txt: 4 comment lines, then two lines per image: the second image is on line 7.
  EXPECT_NE(message.find("images.txt:7"), std::string::npos) << message;
  EXPECT_NE(message.find("duplicate image NAME 'a.jpg'"), std::string::npos) << message;
  EXPECT_NE(message.find("IMAGE_ID 1"), std::string::npos) << message;

  write_colmap_binary(two_image_model("a.jpg", "a.jpg"), dir / "binary");
  message = error_of([&] { read_colmap_binary(dir / "binary"); });
  EXPECT_NE(message.find("images.bin: byte"), std::string::npos) << message;
  EXPECT_NE(message.find("duplicate image name 'a.jpg'"), std::string::npos) << message;
}

TEST(ColmapModelNames, NamesOutsideTheImageFolderAreRefused) {
  const fs::path dir = testing::temp_dir("colmap_escaping_name");
  for (const std::string name : {"../secret.jpg", "sub/../../secret.jpg", "/etc/passwd"}) {
    write_colmap_text(two_image_model("a.jpg", name), dir / "text");
    std::string message = error_of([&] { read_colmap_text(dir / "text"); });
    EXPECT_NE(message.find("images.txt:7"), std::string::npos) << name << ": " << message;
    EXPECT_NE(message.find("inside the image folder"), std::string::npos) << name << ": " << message;

    write_colmap_binary(two_image_model("a.jpg", name), dir / "binary");
    message = error_of([&] { read_colmap_binary(dir / "binary"); });
    EXPECT_NE(message.find("inside the image folder"), std::string::npos) << name << ": " << message;
  }
  // Subfolders and dots inside a name stay allowed (COLMAP writes "cam1/0001.jpg").
  write_colmap_text(two_image_model("cam1/0001.jpg", "cam2/..hidden.jpg"), dir / "ok");
  EXPECT_EQ(read_colmap_text(dir / "ok").images.at(2).name, "cam2/..hidden.jpg");
}

TEST(ColmapModelNames, BinaryCameraDimensionsAreRangeCheckedNotNarrowed) {
  const fs::path dir = testing::temp_dir("colmap_wide_camera");
  write_colmap_binary(two_image_model("a.jpg", "b.jpg"), dir);
  std::string cameras = read_file(dir / "cameras.bin");
  // count (8 bytes), camera_id (4), model_id (4), then width (8) at byte 16, height at 24.
  const uint64_t width = (uint64_t{1} << 32) + 1536;  // read as 1536 when narrowed to int
  std::memcpy(cameras.data() + 16, &width, sizeof(width));
  write_file_atomic(dir / "cameras.bin", cameras);
  std::string message = error_of([&] { read_colmap_binary(dir); });
  EXPECT_NE(message.find("cameras.bin: byte 16: width is 4294968832"), std::string::npos) << message;

  const uint64_t height = uint64_t{1} << 31;
  const uint64_t valid_width = 640;
  std::memcpy(cameras.data() + 16, &valid_width, sizeof(valid_width));
  std::memcpy(cameras.data() + 24, &height, sizeof(height));
  write_file_atomic(dir / "cameras.bin", cameras);
  message = error_of([&] { read_colmap_binary(dir); });
  EXPECT_NE(message.find("byte 24: height is 2147483648"), std::string::npos) << message;
}

}  // namespace
}  // namespace obscura
