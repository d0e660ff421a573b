// `obscura map sfm` and `obscura map align` through the CLI.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "obscura/io/colmap_model.h"
#include "obscura/sfm/similarity_alignment.h"
#include "obscura/testing/process.h"
#include "obscura/testing/scenes.h"
#include "cli_test_support.h"
#include "obscura/testing/testing.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using testing::run_command;
using testing::shell_quote;

std::string cli() { return shell_quote(testing::cli_path().string()) + " -q"; }

TEST(MapSfmCli, WithoutColmapOnPathFailsWithAClearReason) {
  OBSCURA_REQUIRE_DATA();
  const fs::path dir = testing::temp_dir("map_sfm_no_colmap");
  fs::create_directories(dir / "bin");  // a PATH with nothing on it
  const auto run = run_command("PATH=" + shell_quote((dir / "bin").string()) + " " + cli() + " map sfm --images " +
                               shell_quote((testing::fountain_dir() / "images").string()) + " --out " +
                               shell_quote((dir / "sparse").string()));
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("'colmap' was not found on PATH"), std::string::npos) << run.output;
  EXPECT_EQ(std::count(run.output.begin(), run.output.end(), '\n'), 1) << run.output;  // one line
  EXPECT_FALSE(fs::exists(dir / "sparse"));
  EXPECT_FALSE(fs::exists(dir / "sparse.work" / "images"));  // nothing obfuscated in vain
}

// Settings that cannot work are refused with one line before anything is obfuscated.
TEST(MapSfmCli, BadFeatureSettingsAreRefusedBeforeAnyWork) {
  OBSCURA_REQUIRE_DATA();
  const fs::path dir = testing::temp_dir("map_sfm_bad_features");
  const std::string base = cli() + " map sfm --images " + shell_quote((testing::fountain_dir() / "images").string()) +
                           " --obfuscation segment --out " + shell_quote((dir / "sparse").string());
  for (const auto& [arguments, reason] : std::vector<std::pair<std::string, std::string>>{
           {" --sfm-features sift", "--sfm-features: expected auto, colmap or obscura, got 'sift'"},
           {" --features hloc:" + shell_quote((dir / "f.h5").string()), "imported (hloc) features are not supported"},
           {" --fix-intrinsics", "--fix-intrinsics needs the intrinsics as --camera-params"},
           {" --obscura-pairs-per-image 0", "--obscura-pairs-per-image: expected >= 1, got 0"}}) {
    const auto run = run_command(base + arguments);
    EXPECT_EQ(run.exit_code, 1) << arguments << ": " << run.output;
    EXPECT_NE(run.output.find(reason), std::string::npos) << arguments << ": " << run.output;
    EXPECT_EQ(std::count(run.output.begin(), run.output.end(), '\n'), 1) << run.output;
    EXPECT_FALSE(fs::exists(dir / "sparse.work" / "images"));
  }
}

TEST(MapSfmCli, AlignReportsErrorsAndWritesTheAlignedModel) {
  OBSCURA_REQUIRE_DATA();
  const fs::path dir = testing::temp_dir("map_align_cli");
  const fs::path truth_dir = testing::fountain_dir() / "sparse";
  const ColmapModel truth = read_colmap_model(truth_dir);
  Similarity3d arbitrary;
  arbitrary.scale = 3.5;
  arbitrary.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitY()));
  arbitrary.translation = Eigen::Vector3d(-10, 1, 2);
  write_colmap_text(transform_model(truth, arbitrary), dir / "moved");

  const auto run = run_command(cli() + " map align --json --model " + shell_quote((dir / "moved").string()) +
                               " --reference " + shell_quote(truth_dir.string()) + " --out " +
                               shell_quote((dir / "aligned").string()));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json report = nlohmann::json::parse(run.output);
  EXPECT_EQ(report["registered"], 11);
  EXPECT_EQ(report["inliers"], 11);
  EXPECT_LT(report["median_position_error"].get<double>(), 1e-9);
  EXPECT_NEAR(report["transform"]["scale"].get<double>(), 1 / 3.5, 1e-9);
  const ColmapModel aligned = read_colmap_model(dir / "aligned");
  for (const auto& [id, image] : aligned.images) {
    EXPECT_LT(center_distance(image.cam_from_world, truth.find_image(image.name)->cam_from_world), 1e-6);
  }

  const auto text = run_command(cli() + " map align --model " + shell_quote((dir / "moved").string()) +
                                " --reference " + shell_quote(truth_dir.string()));
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("aligned 11 images (11 inliers"), std::string::npos) << text.output;

  // No image names in common: a one-line reason.
  ColmapModel renamed = truth;
  for (auto& [id, image] : renamed.images) image.name = "other_" + image.name;
  write_colmap_text(renamed, dir / "renamed");
  const auto unrelated = run_command(cli() + " map align --model " + shell_quote((dir / "renamed").string()) +
                                     " --reference " + shell_quote(truth_dir.string()));
  EXPECT_EQ(unrelated.exit_code, 1);
  EXPECT_NE(unrelated.output.find("names must agree"), std::string::npos) << unrelated.output;
}

TEST(MapSfmCli, HelpListsTheOptions) {
  const auto sfm = run_command(cli() + " map sfm --help");
  EXPECT_EQ(sfm.exit_code, 0);
  EXPECT_NE(sfm.output.find("--obfuscation"), std::string::npos);
  EXPECT_NE(sfm.output.find("--max-image-size"), std::string::npos);
  for (const char* option : {"--sfm-features", "--features", "--feature-set", "--fix-intrinsics",
                             "--obscura-exhaustive-max-images", "--obscura-pairs-per-image"}) {
    EXPECT_NE(sfm.output.find(option), std::string::npos) << option;
  }
  const auto align = run_command(cli() + " map align --help");
  EXPECT_EQ(align.exit_code, 0);
  EXPECT_NE(align.output.find("--reference"), std::string::npos);
}

}  // namespace
}  // namespace obscura
