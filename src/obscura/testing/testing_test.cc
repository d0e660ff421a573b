#include "obscura/testing/testing.h"

#include <fstream>
#include <stdexcept>

#include <sys/wait.h>
#include <unistd.h>

#include "obscura/util/atomic_file.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

// A fixture name of this process only, so runs of this test do not share one.
std::string unique_name(const std::string& what) { return what + "-" + std::to_string(::getpid()); }

TEST(SharedFixture, IsBuiltOnceAndThenReused) {
  int builds = 0;
  const auto build = [&](const fs::path& dir) {
    ++builds;
    write_file_atomic(dir / "content.txt", "built");
  };
  const std::string name = unique_name("reused");
  const fs::path first = testing::shared_fixture_dir(name, build);
  const fs::path second = testing::shared_fixture_dir(name, build);
  EXPECT_EQ(builds, 1);
  EXPECT_EQ(first, second);
  EXPECT_EQ(read_file(first / "content.txt"), "built");
  fs::remove_all(first);
}

TEST(SharedFixture, AStaleStampIsRebuilt) {
  int builds = 0;
  const auto build = [&](const fs::path& dir) { write_file_atomic(dir / "build.txt", std::to_string(++builds)); };
  const std::string name = unique_name("stale");
  const fs::path dir = testing::shared_fixture_dir(name, build);
  // As if another executable of the same path, or other shared data, had built it.
  write_file_atomic(dir / "fixture.stamp", "another build\n");
  EXPECT_EQ(read_file(testing::shared_fixture_dir(name, build) / "build.txt"), "2");
  fs::remove_all(dir);
}

TEST(SharedFixture, AFailedBuildLeavesNothingAndIsRetried) {
  const std::string name = unique_name("failed");
  fs::path partial;
  EXPECT_THROW(testing::shared_fixture_dir(name,
                                           [&](const fs::path& dir) {
                                             partial = dir;
                                             write_file_atomic(dir / "half.txt", "half");
                                             throw std::runtime_error("build failed");
                                           }),
               std::runtime_error);
  EXPECT_FALSE(partial.empty());
  EXPECT_FALSE(fs::exists(partial));
  const fs::path dir =
      testing::shared_fixture_dir(name, [](const fs::path& d) { write_file_atomic(d / "whole.txt", "whole"); });
  EXPECT_TRUE(fs::exists(dir / "whole.txt"));
  EXPECT_FALSE(fs::exists(dir / "half.txt"));
  fs::remove_all(dir);
}

// ctest runs tests in parallel processes: the one that comes second waits for the first
// one's build and does not build again.
TEST(SharedFixture, ConcurrentProcessesBuildItOnce) {
  const std::string name = unique_name("concurrent");
  const fs::path counter = testing::temp_dir("fixture_counter") / "builds";
  const auto build = [&](const fs::path& dir) {
    std::ofstream(counter, std::ios::app) << "x";
    ::usleep(300 * 1000);
    write_file_atomic(dir / "content.txt", "built");
  };
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    testing::shared_fixture_dir(name, build);
    ::_exit(0);
  }
  const fs::path dir = testing::shared_fixture_dir(name, build);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_EQ(read_file(counter), "x");
  EXPECT_EQ(read_file(dir / "content.txt"), "built");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace obscura
