// `obscura privacy-report` run as a user would.

#include <filesystem>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_support.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/testing/process.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

// The issue's acceptance: `obscura privacy-report` measures every method on Lund (one
// downscaled image keeps the test short) and writes the JSON and the HTML table.
TEST(PrivacyReportCli, ReportsEveryMethodOnLund) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  const fs::path out = testing::temp_dir("privacy_cli");
  const std::string command =
      testing::shell_quote(testing::cli_path().string()) + " --quiet --models-dir " +
      testing::shell_quote(testing::shared_models_dir().string()) + " privacy-report --images " +
      testing::shell_quote((testing::shared_data_dir() / "lund/images").string()) + " --out " +
      testing::shell_quote(out.string()) + " --max-images 1 --max-side 512 --words 8 --jobs 1 --old-attacker-only";
  const testing::CommandResult result = testing::run_command(command);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const nlohmann::json report = nlohmann::json::parse(read_file(out / "privacy.json"));
  const std::string html = read_file(out / "privacy.html");
  ASSERT_EQ(report["images"].size(), 1u);
  std::set<std::string> methods;
  for (const auto& method : report["methods"]) {
    methods.insert(method["scheme"]["method"].get<std::string>());
    EXPECT_NE(html.find(method["name"].get<std::string>()), std::string::npos) << method["name"];
    const auto& text = method["text"];
    EXPECT_GE(text["rendered"].get<int>(), 1);
    EXPECT_LE(text["exact"].get<int>(), text["within_one"].get<int>());
    EXPECT_GT(method["bits_per_pixel"].get<double>(), 0);
    EXPECT_EQ(method["per_image"].size(), 1u);
  }
  for (const MethodInfo& method : list_methods()) EXPECT_TRUE(methods.count(method.name)) << method.name;
  // The labels schemes read segmentations written beside the report.
  EXPECT_TRUE(fs::exists(out / "label-maps/01.png"));
}

// privacy.html shows examples and the privacy-utility chart and renders in a real browser;
// privacy-frontier draws the same chart from the JSON outputs afterwards.
TEST(PrivacyReportCli, ExamplesAndFrontierChartRenderInABrowser) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  const fs::path out = testing::temp_dir("privacy_cli_frontier");
  fs::create_directories(out / "eval-borders");
  write_file_atomic(out / "eval-borders/metrics.json", R"({"recall": {"0.05m_1deg": 0.82, "0.25m_2deg": 0.91}})");
  write_file_atomic(out / "recall.json", R"json({"schemes": {
      "original": {"recall": {"0.25m_2deg": 1.0, "0.05m_1deg": 1.0}},
      "segment(granularity=fine,render=borders,text-filter=1)": {"metrics": "eval-borders/metrics.json"}}})json");
  const std::string cli = testing::shell_quote(testing::cli_path().string()) + " --quiet --models-dir " +
                          testing::shell_quote(testing::shared_models_dir().string());
  const fs::path report_dir = out / "report";
  const testing::CommandResult result = testing::run_command(
      cli + " privacy-report --images " + testing::shell_quote((testing::shared_data_dir() / "lund/images").string()) +
      " --out " + testing::shell_quote(report_dir.string()) +
      " --max-images 1 --max-side 384 --words 4 --jobs 1 --examples 1 --recall " +
      testing::shell_quote((out / "recall.json").string()) +
      " --methods original 'segment(granularity=fine,render=borders,text-filter=1)'");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const std::string html = read_file(report_dir / "privacy.html");
  EXPECT_NE(html.find("Privacy and utility"), std::string::npos);
  EXPECT_NE(html.find("<h3>01.jpg</h3>"), std::string::npos);
  ASSERT_TRUE(fs::exists(report_dir / "frontier.svg"));
  const nlohmann::json report = nlohmann::json::parse(read_file(report_dir / "privacy.json"));
  EXPECT_TRUE(report["methods"][0].contains("text_calibrated"));
  EXPECT_EQ(report["methods"][0]["text"]["rendered"],
            report["methods"][0]["text"]["sign"]["rendered"].get<int>() +
                report["methods"][0]["text"]["surface"]["rendered"].get<int>());

  const testing::CommandResult chart =
      testing::run_command(cli + " privacy-frontier --privacy " + testing::shell_quote((report_dir / "privacy.json").string()) +
                           " --recall " + testing::shell_quote((out / "recall.json").string()) + " --out " +
                           testing::shell_quote((out / "frontier.svg").string()));
  ASSERT_EQ(chart.exit_code, 0) << chart.output;
  EXPECT_EQ(read_file(out / "frontier.svg"), read_file(report_dir / "frontier.svg"));
  EXPECT_NE(chart.output.find("\"recall_0.05m_1deg\": 0.82"), std::string::npos) << chart.output;

  if (!fs::exists("/usr/bin/chromium")) GTEST_SKIP() << "chromium not installed: privacy.html not rendered";
  const auto shot = testing::run_command(
      testing::shell_quote((fs::path(OBSCURA_SOURCE_DIR) / "scripts/screenshot_report.sh").string()) + " " +
      testing::shell_quote((report_dir / "privacy.html").string()) + " " +
      testing::shell_quote((out / "privacy.png").string()));
  EXPECT_EQ(shot.exit_code, 0) << shot.output;
  EXPECT_GT(fs::file_size(out / "privacy.png"), 10000u);
}

TEST(PrivacyReportCli, FailsWithAReasonOnBadInput) {
  const fs::path out = testing::temp_dir("privacy_cli_bad");
  const std::string cli = testing::shell_quote(testing::cli_path().string());
  testing::CommandResult result = testing::run_command(cli + " privacy-report --help");
  EXPECT_EQ(result.exit_code, 0);
  EXPECT_NE(result.output.find("privacy.json"), std::string::npos) << result.output;
  result = testing::run_command(cli + " privacy-report --images /nonexistent --out " +
                                                       testing::shell_quote(out.string()));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.output.find("/nonexistent is not a folder"), std::string::npos) << result.output;
  result = testing::run_command(cli + " privacy-report --images " + testing::shell_quote(out.string()) + " --out " +
                                testing::shell_quote(out.string()) + " --methods 'nosuch'");
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.output.find("nosuch"), std::string::npos) << result.output;
  EXPECT_FALSE(fs::exists(out / "privacy.json"));
}

}  // namespace
}  // namespace obscura
