// Output paths: a bad one is refused up front, and a failed rename reports its real cause.

#include "obscura/util/atomic_file.h"

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/atomic_folder.h"
#include "obscura/util/output_path.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using testing::error_of;

size_t entries_in(const fs::path& dir) {
  return static_cast<size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

// The rename's error used to be overwritten by the clean-up's ("...: Success").
TEST(AtomicFile, FailedCommitReportsTheRenameErrorAndRemovesTheTemporary) {
  const fs::path dir = testing::temp_dir("atomic_commit_error");
  fs::create_directories(dir / "taken" / "child");
  const fs::path temporary = temporary_sibling(dir / "taken");
  write_file_atomic(temporary, "finished");
  const std::string message = error_of([&] { commit_atomic(temporary, dir / "taken"); });
  EXPECT_NE(message.find("cannot move the finished file into place at"), std::string::npos) << message;
  EXPECT_EQ(message.find("Success"), std::string::npos) << message;
  EXPECT_TRUE(message.find("directory") != std::string::npos || message.find("Directory") != std::string::npos)
      << message;
  EXPECT_FALSE(fs::exists(temporary));
}

TEST(AtomicFile, CheckOutputFileRefusesDirectoriesAndMissingFolders) {
  const fs::path dir = testing::temp_dir("atomic_check_output");
  EXPECT_NE(error_of([&] { check_output_file(dir, "--out"); }).find("is a directory; expected a file path"),
            std::string::npos);
  EXPECT_NE(error_of([&] { check_output_file(dir / "absent" / "map.obscura", "--out"); }).find("does not exist"),
            std::string::npos);
  EXPECT_EQ(error_of([&] { check_output_file(dir / "map.obscura", "--out"); }), "no error");
}

TEST(AtomicFolder, ReplacesTheOwnedFilesAsOneUnitAndKeepsTheRest) {
  const fs::path dir = testing::temp_dir("atomic_folder") / "out";
  const std::vector<std::string> owned = {"metrics.json", "results.txt", "extra.json"};
  replace_folder_atomic(dir, owned, [](const fs::path& staging) {
    write_file_atomic(staging / "metrics.json", "run 1");
    write_file_atomic(staging / "results.txt", "run 1");
    write_file_atomic(staging / "extra.json", "run 1 only");
  });
  write_file_atomic(dir / "map.obscura", "the map");  // not the writer's: carried over
  fs::create_directories(dir / "cache");
  write_file_atomic(dir / "cache" / "f.bin", "cached");

  replace_folder_atomic(dir, owned, [](const fs::path& staging) {
    EXPECT_EQ(entries_in(staging), 0u);  // a fresh folder
    write_file_atomic(staging / "metrics.json", "run 2");
    write_file_atomic(staging / "results.txt", "run 2");
  });
  EXPECT_EQ(read_file(dir / "metrics.json"), "run 2");
  EXPECT_EQ(read_file(dir / "results.txt"), "run 2");
  EXPECT_FALSE(fs::exists(dir / "extra.json"));  // run 1's extra would mix two runs
  EXPECT_EQ(read_file(dir / "map.obscura"), "the map");
  EXPECT_EQ(read_file(dir / "cache" / "f.bin"), "cached");
  EXPECT_EQ(entries_in(dir.parent_path()), 1u);  // no staging folder left beside it
}

TEST(AtomicFolder, AFailedWriteLeavesThePreviousOutputAndNoStagingFolder) {
  const fs::path dir = testing::temp_dir("atomic_folder_fail") / "out";
  replace_folder_atomic(dir, {"a.txt"}, [](const fs::path& staging) { write_file_atomic(staging / "a.txt", "old"); });
  EXPECT_THROW(replace_folder_atomic(dir, {"a.txt"},
                                     [](const fs::path& staging) {
                                       write_file_atomic(staging / "a.txt", "new");
                                       fail("killed half way");
                                     }),
               Error);
  EXPECT_EQ(read_file(dir / "a.txt"), "old");
  EXPECT_EQ(entries_in(dir.parent_path()), 1u);
}

TEST(AtomicFolder, StagingFoldersOfDeadRunsAreRemoved) {
  const fs::path parent = testing::temp_dir("atomic_folder_stale");
  // pid 2^22 + 1 is above Linux's pid_max limit, so no process has it.
  fs::create_directories(parent / ".out.staging-4194305");
  write_file_atomic(parent / ".out.staging-4194305" / ".metrics.json.tmp.1.0", "half");
  replace_folder_atomic(parent / "out", {"a.txt"},
                        [](const fs::path& staging) { write_file_atomic(staging / "a.txt", "x"); });
  EXPECT_FALSE(fs::exists(parent / ".out.staging-4194305"));
  EXPECT_EQ(entries_in(parent), 1u);
}

}  // namespace
}  // namespace obscura
