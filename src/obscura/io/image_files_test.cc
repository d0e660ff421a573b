#include "obscura/io/image_files.h"

#include <fstream>

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

TEST(ImageFiles, ListsImagesRecursivelySortedWithLexicalNames) {
  const fs::path dir = testing::temp_dir("image_files");
  const fs::path outside = testing::temp_dir("image_files_outside");
  fs::create_directories(dir / "sub");
  for (const fs::path& file : {dir / "b.JPG", dir / "sub/a.png", dir / "notes.txt", dir / "c.pbm", outside / "x.jpg"}) {
    std::ofstream(file) << "x";
  }
  fs::create_symlink(outside / "x.jpg", dir / "linked.jpg");

  std::vector<std::string> photos;
  for (const ImageFile& file : list_image_files(dir, ImageFileKind::kPhoto)) photos.push_back(file.name);
  // The link is named where it lies, not '../image_files_outside/x.jpg'.
  EXPECT_EQ(photos, (std::vector<std::string>{"b.JPG", "linked.jpg", "sub/a.png"}));

  std::vector<std::string> any;
  for (const ImageFile& file : list_image_files(dir, ImageFileKind::kAny)) any.push_back(file.name);
  EXPECT_EQ(any, (std::vector<std::string>{"b.JPG", "c.pbm", "linked.jpg", "sub/a.png"}));
  EXPECT_TRUE(has_image_extension("a.pbm.zst", ImageFileKind::kAny));
  EXPECT_FALSE(has_image_extension("a.pbm.zst", ImageFileKind::kPhoto));
}

}  // namespace
}  // namespace obscura
