// `obscura localize --queries`: hloc's query list against one map, end to end.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_support.h"
#include "obscura/io/image_codec.h"
#include "obscura/io/pose_file.h"
#include "obscura/testing/process.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using testing::run_command;
using testing::shell_quote;

class LocalizeListCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    OBSCURA_REQUIRE_DATA();
    OBSCURA_REQUIRE_MODELS();
    const testing::SmallFountain& scene = testing::small_fountain();
    dir_ = testing::temp_dir("localize_list_cli");
    const Camera camera = scene.camera(scene.queries[0]);
    write_image(dir_ / "blank.png", cv::Mat(camera.height, camera.width, CV_8UC3, cv::Scalar::all(128)),
                ImageFormat::png);
    fs::copy_file(scene.image("0005.jpg"), dir_ / "0005.jpg");
    list_ = "# name MODEL W H PARAMS\n0005.jpg " + camera.to_string() + "\nblank.png " + camera.to_string() + "\n";
    command_ = shell_quote(testing::cli_path().string()) + " --models-dir " +
               shell_quote(testing::shared_models_dir().string()) + " localize --map " +
               shell_quote(scene.map("original").string()) + " --images " + shell_quote(dir_.string()) +
               " --queries " + shell_quote((dir_ / "queries.txt").string()) + " --out " +
               shell_quote((dir_ / "results.txt").string());
  }

  fs::path dir_;
  std::string list_, command_;
};

TEST_F(LocalizeListCliTest, WritesEveryQueryWithTheFallbackPoseAndDetails) {
  write_file_atomic(dir_ / "queries.txt", list_);
  const auto run = run_command(command_ + " --jobs 2 --fallback-pose top-reference --json " +
                               shell_quote((dir_ / "details.json").string()));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("2 queries: 1 localized, 1 with the top reference's pose, 0 without a pose"),
            std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("blank.png not localized"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find('\r'), std::string::npos) << "progress drawn while piped: " << run.output;
  const std::vector<NamedPose> poses = read_pose_file(dir_ / "results.txt");
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].name, "0005.jpg");
  EXPECT_EQ(poses[1].name, "blank.png");
  const nlohmann::json details = nlohmann::json::parse(read_file(dir_ / "details.json"));
  ASSERT_EQ(details["per_query"].size(), 2u);
  EXPECT_TRUE(details["per_query"][0]["localized"].get<bool>());
  const std::string reference = details["per_query"][1]["fallback_reference"].get<std::string>();
  EXPECT_EQ(poses[1].cam_from_world.translation, testing::small_fountain().cam_from_world(reference).translation);

  // Without the fallback the blank query has no line.
  ASSERT_EQ(run_command(command_).exit_code, 0);
  ASSERT_EQ(read_pose_file(dir_ / "results.txt").size(), 1u);
}

TEST_F(LocalizeListCliTest, AMalformedLineNamesItsLineAndWritesNothing) {
  write_file_atomic(dir_ / "queries.txt", list_ + "0006.jpg PINHOLE 384 256 300\n");
  auto run = run_command(command_ + " 2>&1");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("queries.txt:4: query 0006.jpg: camera PINHOLE: expected 4 parameters"),
            std::string::npos)
      << run.output;
  EXPECT_FALSE(fs::exists(dir_ / "results.txt"));

  write_file_atomic(dir_ / "queries.txt", list_ + "absent.jpg " + testing::small_fountain().camera("0005.jpg").to_string());
  run = run_command(command_ + " 2>&1");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("query list line 4: no image absent.jpg"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(dir_ / "results.txt"));

  run = run_command(command_ + " --image " + shell_quote((dir_ / "0005.jpg").string()) + " 2>&1");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("give --image and --camera, or --queries"), std::string::npos) << run.output;
}

}  // namespace
}  // namespace obscura
