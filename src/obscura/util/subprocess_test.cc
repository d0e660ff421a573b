#include "obscura/util/subprocess.h"

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

TEST(Subprocess, FindsExecutablesOnTheGivenPathOnly) {
  const fs::path dir = testing::temp_dir("subprocess_find");
  write_file_atomic(dir / "tool", "#!/bin/sh\n");
  write_file_atomic(dir / "data", "not executable");
  fs::permissions(dir / "tool", fs::perms::owner_all);
  EXPECT_EQ(find_executable("tool", "/nonexistent:" + dir.string()), dir / "tool");
  EXPECT_TRUE(find_executable("data", dir.string()).empty());
  EXPECT_TRUE(find_executable("tool", "/nonexistent").empty());
  EXPECT_TRUE(find_executable("", dir.string()).empty());
  EXPECT_EQ(find_executable((dir / "tool").string(), ""), dir / "tool");
}

TEST(Subprocess, ArgumentsReachTheProgramVerbatimWithoutAShell) {
  const fs::path dir = testing::temp_dir("subprocess_run");
  const fs::path log = dir / "log.txt";
  const fs::path marker = dir / "marker";
  const std::string hostile = "$(touch " + marker.string() + "); `touch " + marker.string() + "` | ; 'x\"";
  ASSERT_EQ(run_subprocess({"/bin/echo", hostile, "two words"}, log), 0);
  EXPECT_EQ(read_file(log), hostile + " two words\n");
  EXPECT_FALSE(fs::exists(marker));
  // Output is appended, stderr included.
  EXPECT_NE(run_subprocess({"ls", (dir / "missing-file").string()}, log), 0);
  const std::string both = read_file(log);
  EXPECT_EQ(both.rfind(hostile, 0), 0u);
  EXPECT_NE(both.find("missing-file"), std::string::npos);
}

TEST(Subprocess, ExitStatusAndMissingProgram) {
  const fs::path log = testing::temp_dir("subprocess_status") / "log.txt";
  EXPECT_EQ(run_subprocess({"false"}, log), 1);
  EXPECT_EQ(run_subprocess({"true"}, log), 0);
  try {
    run_subprocess({"obscura-no-such-program"}, log);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("obscura-no-such-program' was not found on PATH"), std::string::npos) << e.what();
  }
  EXPECT_THROW(run_subprocess({}, log), Error);
}

TEST(Subprocess, FileTailStartsAtALine) {
  const fs::path file = testing::temp_dir("subprocess_tail") / "log.txt";
  write_file_atomic(file, "first line\nsecond line\nthird\n");
  EXPECT_EQ(file_tail(file, 100), "first line\nsecond line\nthird\n");
  EXPECT_EQ(file_tail(file, 14), "third\n");
  EXPECT_EQ(file_tail(file.string() + ".missing", 10), "");
}

}  // namespace
}  // namespace obscura
