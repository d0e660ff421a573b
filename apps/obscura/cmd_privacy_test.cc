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

// The acceptance: `obscura privacy-report` measures every method on Lund (one
// downscaled image keeps the test short) and writes the JSON and the HTML table.
TEST(PrivacyReportCli, ReportsEveryMethodOnLund) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  const fs::path out = testing::temp_dir("privacy_cli");
  const std::string command =
      testing::shell_quote(testing::cli_path().string()) + " --quiet --models-dir " +
      testing::shell_quote(testing::shared_models_dir().string()) + " privacy-report --images " +
      testing::shell_quote((testing::shared_data_dir() / "lund/images").string()) + " --out " +
      testing::shell_quote(out.string()) + " --max-images 1 --max-side 512 --words 8 --jobs 1";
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
