#include "obscura/sfm/colmap_runner.h"

#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/error.h"
#include "obscura/util/subprocess.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using testing::error_of;

TEST(ColmapRunner, OptionsAreChecked) {
  ColmapOptions options;
  EXPECT_NO_THROW(options.check());
  options.camera_model = "PINHOLEX";
  EXPECT_NE(error_of([&] { options.check(); }).find("--camera-model"), std::string::npos);
  options = {};
  options.matcher = "spatial";
  EXPECT_NE(error_of([&] { options.check(); }).find("--matcher"), std::string::npos);
  options = {};
  options.matcher = "vocab_tree";
  EXPECT_NE(error_of([&] { options.check(); }).find("--vocab-tree"), std::string::npos);
  options = {};
  options.camera_params = "1379.7,1382,760.6,503.7";
  EXPECT_NO_THROW(options.check());
  options.camera_params = "1379.7,,760";
  EXPECT_NE(error_of([&] { options.check(); }).find("--camera-params"), std::string::npos);
  options.camera_params = "f=1379";
  EXPECT_THROW(options.check(), Error);
  // Every COLMAP model is accepted (each reads back); a parameter count that does not fit is refused first.
  options = {};
  options.camera_model = "THIN_PRISM_FISHEYE";
  EXPECT_NO_THROW(options.check());
  options.camera_model = "PINHOLE";
  options.camera_params = "1379.7,760.6,503.7";
  EXPECT_NE(error_of([&] { options.check(); }).find("3 values, but PINHOLE has 4 (fx, fy, cx, cy)"), std::string::npos);
  options = {};
  options.max_image_size = -1;
  EXPECT_THROW(options.check(), Error);
  options = {};
  options.threads = 0;
  EXPECT_THROW(options.check(), Error);
  options = {};
  options.fix_intrinsics = true;
  EXPECT_NE(error_of([&] { options.check(); }).find("--fix-intrinsics needs"), std::string::npos);
}

TEST(ColmapRunner, AutoMatcherIsExhaustiveForSmallScenes) {
  ColmapOptions options;
  EXPECT_EQ(choose_matcher(options, 11), "exhaustive");
  EXPECT_EQ(choose_matcher(options, options.exhaustive_max_images), "exhaustive");
  EXPECT_EQ(choose_matcher(options, options.exhaustive_max_images + 1), "sequential");
  const fs::path tree = testing::temp_dir("colmap_vocab") / "tree.bin";
  std::ofstream(tree) << "x";
  options.vocab_tree = tree;
  EXPECT_EQ(choose_matcher(options, 5000), "vocab_tree");
  options.matcher = "sequential";
  EXPECT_EQ(choose_matcher(options, 3), "sequential");
}

TEST(ColmapRunner, MissingProgramIsAClearError) {
  const fs::path dir = testing::temp_dir("colmap_missing");
  fs::create_directories(dir / "images");
  ColmapOptions options;
  options.executable = "obscura-colmap-not-installed";
  const std::string message =
      error_of([&] { run_colmap_reconstruction(dir / "images", dir / "work", dir / "out", options); });
  EXPECT_NE(message.find("'obscura-colmap-not-installed' was not found on PATH"), std::string::npos) << message;
  EXPECT_NE(message.find("Debian package colmap"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "out"));

  // The default program name with a PATH that lacks it.
  const char* saved = std::getenv("PATH");
  const std::string path = saved ? saved : "";
  setenv("PATH", (dir / "images").c_str(), 1);
  const std::string default_message = error_of([&] { require_colmap(ColmapOptions{}); });
  setenv("PATH", path.c_str(), 1);
  EXPECT_NE(default_message.find("'colmap' was not found on PATH"), std::string::npos) << default_message;
}

// The options of COLMAP 3.8's feature_extractor, exhaustive_matcher and mapper that
// the SIFT path passes, as `colmap COMMAND -h` lists them; `extraction` is the prefix
// SIFT's options have.
std::string help_listing(const std::string& extraction) {
  std::string listing;
  const std::vector<std::string> options = {
      "--database_path", "--image_path", "--output_path", "--ImageReader.camera_model", "--ImageReader.single_camera",
      "--" + extraction + ".use_gpu", "--" + extraction + ".num_threads", "--" + extraction + ".max_num_features",
      "--SiftMatching.use_gpu", "--SiftMatching.num_threads", "--Mapper.num_threads", "--Mapper.min_num_matches"};
  for (const std::string& option : options) {
    listing += "  " + option + " arg\n";
  }
  return listing;
}

// A stand-in for `colmap` that answers -h with `listing` and fails every step.
fs::path fake_colmap(const fs::path& dir, const std::string& listing) {
  const fs::path fake = dir / "fake-colmap";
  std::ofstream(fake) << "#!/bin/sh\nif [ \"$2\" = -h ]; then\ncat <<'EOF'\n" << listing
                      << "EOF\nexit 0\nfi\necho \"$1 started\"\necho '  ERROR: no good pair found'\necho\nexit 3\n";
  fs::permissions(fake, fs::perms::owner_all);
  return fake;
}

// A temporary folder with images/a.jpg and images/b.jpg (their bytes never read: the
// fake COLMAP fails or is refused before).
fs::path folder_with_two_images(const std::string& name) {
  const fs::path dir = testing::temp_dir(name);
  fs::create_directories(dir / "images");
  std::ofstream(dir / "images" / "a.jpg") << "x";
  std::ofstream(dir / "images" / "b.jpg") << "x";
  return dir;
}

// A step that fails ends the run with a one-line reason: the last line COLMAP logged.
TEST(ColmapRunner, FailingStepReportsTheLastLogLine) {
  const fs::path dir = folder_with_two_images("colmap_failing");
  ColmapOptions options;
  options.executable = fake_colmap(dir, help_listing("SiftExtraction")).string();
  const std::string message =
      error_of([&] { run_colmap_reconstruction(dir / "images", dir / "work", dir / "out", options); });
  EXPECT_EQ(message, "colmap feature_extractor failed (exit status 3): ERROR: no good pair found (log: " +
                         (dir / "work" / "colmap.log").string() + ")");
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// A COLMAP whose options were renamed (FeatureExtraction.* after 3.8) is refused before
// any step runs, naming each option it lacks.
TEST(ColmapRunner, RenamedOptionsAreRefusedBeforeAnyStep) {
  const fs::path dir = folder_with_two_images("colmap_renamed");
  ColmapOptions options;
  options.executable = fake_colmap(dir, help_listing("FeatureExtraction")).string();
  const std::string message =
      error_of([&] { run_colmap_reconstruction(dir / "images", dir / "work", dir / "out", options); });
  EXPECT_NE(message.find("lacks options feature_extractor --SiftExtraction.use_gpu, feature_extractor "
                         "--SiftExtraction.num_threads, feature_extractor --SiftExtraction.max_num_features:"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("COLMAP 3.8"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "work" / "colmap.log"));  // no step ran
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// The installed COLMAP knows every option either path passes.
TEST(ColmapRunner, InstalledColmapHasTheOptionsUsed) {
  if (find_executable("colmap").empty()) GTEST_SKIP() << "colmap is not installed (Debian package colmap)";
  ColmapOptions options;
  options.camera_params = "1379.7,1382,760.6,503.7";
  options.camera_model = "PINHOLE";
  options.fix_intrinsics = true;
  options.max_image_size = 800;
  EXPECT_NO_THROW(check_colmap_installation(options, testing::temp_dir("colmap_installed")));
}

TEST(ColmapRunner, TooFewImagesIsAnErrorBeforeColmapRuns) {
  if (find_executable("colmap").empty()) GTEST_SKIP() << "colmap is not installed (Debian package colmap)";
  const fs::path dir = testing::temp_dir("colmap_empty");
  fs::create_directories(dir / "images");
  const std::string message = error_of([&] { run_colmap_reconstruction(dir / "images", dir / "work", dir / "out", {}); });
  EXPECT_NE(message.find("SfM needs at least 2"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "work" / "database.db"));
}

}  // namespace
}  // namespace obscura
