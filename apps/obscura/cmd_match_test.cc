// The `obscura match` subcommand, run as a user would.
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli_test_support.h"
#include "obscura/features/hloc_h5.h"
#include "obscura/features/hloc_pairs.h"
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
  // The same keypoints paired at random would rarely lie on each other's epipolar lines.
  EXPECT_LT(report["chance_consistent"].get<double>(), 0.1 * report["matches"].get<int>()) << report.dump(2);
  // Correct matches of original photos under laser-scanned poses are sub-pixel precise,
  // and none of them can be beyond the 2 px threshold that made them correct.
  const double median_error = report["consistent_median_error_px"].get<double>();
  EXPECT_GT(median_error, 0.0);
  EXPECT_LT(median_error, 0.5);
  const cv::Mat image = cv::imread(out.string());
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 2400);  // both 1536-px images side by side, scaled to the maximum width
}

// --export-h5 writes what was matched as hloc reads it: the two images' features, the
// pair in pairs.txt and its matches, all counts as reported.
TEST(MatchCommand, ExportsFeaturesAndMatchesForHloc) {
  OBSCURA_REQUIRE_DATA();
  const auto scene = testing::shared_data_dir() / "strecha" / "fountain-P11";
  const auto dir = testing::temp_dir("match_command_h5");
  const CliRun run = run_cli("-q match --features sift --set max_size=768 --json --obfuscation segment " +
                             (scene / "images" / "0004.jpg").string() + " " + (scene / "images" / "0005.jpg").string() +
                             " --out " + (dir / "viz.png").string() + " --export-h5 " + (dir / "h5").string());
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json report = nlohmann::json::parse(run.output);
  EXPECT_EQ(report["export_h5"], (dir / "h5").string());
  EXPECT_EQ(list_hloc_features(dir / "h5" / "features.h5"), (std::vector<std::string>{"0004.jpg", "0005.jpg"}));
  const Features a = read_hloc_features(dir / "h5" / "features.h5", "0004.jpg");
  const Features b = read_hloc_features(dir / "h5" / "features.h5", "0005.jpg");
  EXPECT_EQ(a.size(), report["keypoints_a"].get<size_t>());
  EXPECT_EQ(b.size(), report["keypoints_b"].get<size_t>());
  EXPECT_NEAR(cv::norm(a.descriptors.row(0)), 1.0, 1e-5);  // L2-normalised for hloc's matchers
  const std::vector<Match> matches =
      read_hloc_matches(dir / "h5" / "matches.h5", "0004.jpg", "0005.jpg", a.size(), b.size());
  EXPECT_EQ(matches.size(), report["matches"].get<size_t>());
  EXPECT_GT(matches.size(), 50u);
  const HlocPairs pairs = read_hloc_pairs(dir / "h5" / "pairs.txt");
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs.begin()->first, "0004.jpg");
  EXPECT_EQ(pairs.begin()->second, (std::vector<std::string>{"0005.jpg"}));

  const CliRun same = run_cli("match " + (scene / "images" / "0004.jpg").string() + " " +
                              (scene / "images" / "0004.jpg").string() + " --out " + (dir / "v.png").string() +
                              " --export-h5 " + (dir / "same").string());
  EXPECT_EQ(same.code, 1);
  EXPECT_NE(same.output.find("both images are named 0004.jpg"), std::string::npos) << same.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "same"));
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
