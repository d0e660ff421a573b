// `obscura map build` and `map check` as a user would run them.

#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_support.h"
#include "obscura/testing/process.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

// It used to build every reference, then fail with "cannot move the finished file into
// place ...: Success" and delete the finished build.
TEST(MapBuildCli, ExistingDirectoryAsOutSaysWhyInOneLineAndExitsNonZero) {
  const fs::path dir = testing::temp_dir("map_build_out_dir_cli");
  fs::create_directories(dir / "existing");
  const testing::CommandResult run = testing::run_command(
      testing::shell_quote(testing::cli_path().string()) + " -q map build --images " +
      testing::shell_quote((dir / "no-images").string()) + " --model " + testing::shell_quote((dir / "no-model").string()) +
      " --out " + testing::shell_quote((dir / "existing").string()));
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.output.find("is a directory; expected a file path"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("Success"), std::string::npos) << run.output;
}

TEST(MapCheckCli, SaysHowManyReferencesMatchTheirNeighboursAndNamesTheOthers) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  const std::string cli = testing::shell_quote(testing::cli_path().string()) + " -q --models-dir " +
                          testing::shell_quote(testing::shared_models_dir().string()) + " map check ";
  const std::string map = testing::shell_quote(testing::small_fountain().map("original").string());
  const testing::CommandResult text = testing::run_command(cli + map);
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("5 of 5 references matchable (1.00)"), std::string::npos) << text.output;
  EXPECT_EQ(text.output.find("unmatchable:"), std::string::npos) << text.output;

  const testing::CommandResult json = testing::run_command(cli + map + " --json --neighbours 1 2>/dev/null");
  ASSERT_EQ(json.exit_code, 0) << json.output;
  const nlohmann::json summary = nlohmann::json::parse(json.output);
  EXPECT_EQ(summary["references"], 5);
  EXPECT_EQ(summary["matchable"], 5);
  EXPECT_EQ(summary["per_reference"][0]["neighbours"].size(), 1u);

  const testing::CommandResult missing = testing::run_command(cli + "/nonexistent/map.obscura");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("/nonexistent/map.obscura"), std::string::npos) << missing.output;
  const testing::CommandResult bad = testing::run_command(cli + map + " --neighbours 0");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("neighbours must be >= 1"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace obscura
