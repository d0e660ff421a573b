// `obscura map build` as a user would run it: what it says when the output path is wrong.

#include <filesystem>

#include <gtest/gtest.h>

#include "cli_test_support.h"
#include "obscura/testing/process.h"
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

}  // namespace
}  // namespace obscura
