// `map build --out` with a path that cannot take the map fails before any work.

#include <gtest/gtest.h>

#include "obscura/map/map_builder.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using testing::error_of;

// It used to build every reference, then fail with "cannot move the finished file into
// place ...: Success" and delete the finished build.
TEST(MapBuildOutput, ExistingDirectoryIsRefusedBeforeAnyWork) {
  const fs::path dir = testing::temp_dir("map_build_out_dir");
  fs::create_directories(dir / "existing");
  MapBuildOptions options;
  // Neither exists: an error about them would mean the build started before the check.
  options.images_dir = dir / "no-images";
  options.model_dir = dir / "no-model";
  const std::string message = error_of([&] { build_map(options, dir / "existing"); });
  EXPECT_NE(message.find((dir / "existing").string() + " is a directory"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "existing.partial"));

  const std::string missing = error_of([&] { build_map(options, dir / "absent" / "map.obscura"); });
  EXPECT_NE(missing.find("does not exist"), std::string::npos) << missing;
  EXPECT_EQ(missing.find("no-model"), std::string::npos) << missing;

  const std::string merge = error_of([&] { merge_map_shards({dir / "shard"}, dir / "existing"); });
  EXPECT_NE(merge.find("is a directory"), std::string::npos) << merge;
}

}  // namespace
}  // namespace obscura
