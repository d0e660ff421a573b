// The `obscura match` subcommand, run as a user would.
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli_test_support.h"
#include "obscura/testing/testing.h"

namespace obscura {
namespace {

struct CliRun {
  int code;
  std::string output;
};

CliRun run_cli(const std::string& arguments) {
  const std::string command = testing::cli_path().string() + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  std::array<char, 4096> buffer;
  while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WEXITSTATUS(status), output};
}

TEST(MatchCommand, CountsGroundTruthConsistentMatchesAsJson) {
  OBSCURA_REQUIRE_DATA();
  const auto scene = testing::shared_data_dir() / "strecha" / "fountain-P11";
  const auto out = testing::temp_dir("match_command") / "viz.png";
  const CliRun run = run_cli("-q match --features sift --set max_size=768 --json --model " +
                          (scene / "sparse").string() + " " + (scene / "images" / "0004.jpg").string() +
                          " " + (scene / "images" / "0005.jpg").string() + " --out " + out.string());
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json report = nlohmann::json::parse(run.output);
  EXPECT_GT(report["matches"].get<int>(), 200);
  EXPECT_EQ(report["consistent"].get<int>() + report["inconsistent"].get<int>(), report["matches"].get<int>());
  EXPECT_GT(report["consistent_fraction"].get<double>(), 0.9);
  const cv::Mat image = cv::imread(out.string());
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 2400);  // both 1536-px images side by side, scaled to the maximum width
}

TEST(MatchCommand, MatchesObfuscatedImages) {
  OBSCURA_REQUIRE_DATA();
  const auto scene = testing::shared_data_dir() / "strecha" / "fountain-P11";
  const auto out = testing::temp_dir("match_command_obfuscated") / "viz.jpg";
  const std::string images = (scene / "images" / "0004.jpg").string() + " " +
                             (scene / "images" / "0005.jpg").string();
  const CliRun run = run_cli("-q match --features sift --set max_size=768 --json --obfuscation pixelize "
                             "--model " + (scene / "sparse").string() + " " + images + " --out " + out.string());
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json report = nlohmann::json::parse(run.output);
  EXPECT_EQ(report["obfuscation_a"], "pixelize");
  EXPECT_EQ(report["obfuscation_b"], "pixelize");
  EXPECT_GT(report["matches"].get<int>(), 0);
  const CliRun bad = run_cli("match --obfuscation nosuchmethod " + images + " --out " + out.string());
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.output.find("nosuchmethod"), std::string::npos) << bad.output;
}

TEST(MatchCommand, FailsWithOneLineReasons) {
  const auto dir = testing::temp_dir("match_command_errors");
  cv::imwrite((dir / "a.png").string(), cv::Mat(64, 64, CV_8U, cv::Scalar(100)));
  CliRun run = run_cli("match " + (dir / "missing.png").string() + " " + (dir / "a.png").string() +
                    " --out " + (dir / "v.png").string());
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.output.find("missing.png: no such image file"), std::string::npos) << run.output;
  EXPECT_EQ(std::count(run.output.begin(), run.output.end(), '\n'), 1) << run.output;

  run = run_cli("match --set nonsense=1 " + (dir / "a.png").string() + " " + (dir / "a.png").string() +
                " --out " + (dir / "v.png").string());
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.output.find("nonsense"), std::string::npos) << run.output;

  run = run_cli("match " + (dir / "a.png").string() + " " + (dir / "a.png").string() + " --out " +
                (dir / "v.png").string() + " --model " + dir.string());
  EXPECT_EQ(run.code, 1) << run.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "v.png"));

  run = run_cli("match --features surf a b --out c.png");
  EXPECT_EQ(run.code, 2) << run.output;
  EXPECT_EQ(run_cli("match --help").code, 0);
}

}  // namespace
}  // namespace obscura
