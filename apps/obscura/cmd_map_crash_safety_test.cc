// `obscura map build` SIGKILLed at random points: the previous map at --out stays intact
// (byte for byte) and a resumed build gives the same map as an uninterrupted one.
// OBSCURA_CRASH_TRIALS (default 3) and OBSCURA_CRASH_SEED (default 1) set the trials;
// scripts/crash_safety.sh runs the long variant.

#include <cstdlib>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "cli_test_support.h"
#include "obscura/map/map_database.h"
#include "obscura/testing/process.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/random.h"
#include "obscura/util/sha256.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using testing::env_int;

// Everything a map holds apart from its creation time, as one digest.
std::string map_contents(const fs::path& path) {
  MapDatabase map = MapDatabase::open(path);
  const MapMetadata metadata = map.read_metadata();
  std::string all = metadata.obfuscation.dump() + metadata.features.dump() + metadata.retrieval.dump() +
                    map_state_name(metadata.state) + std::to_string(metadata.seed);
  for (const MapReference& reference : map.read_references(/*with_images=*/true)) {
    all += reference.name + reference.camera.to_string() + reference.image_format + sha256_hex(reference.image) +
           sha256_hex(reference.features) + sha256_hex(reference.labels);
    for (int i = 0; i < 4; ++i) all += fmt::format(" {}", reference.cam_from_world.rotation.coeffs()[i]);
    for (int i = 0; i < 3; ++i) all += fmt::format(" {}", reference.cam_from_world.translation[i]);
  }
  for (const char* blob : {"global_descriptors", "vlad_vocabulary"}) all += sha256_hex(map.get_blob(blob).value_or(""));
  return sha256_hex(all);
}

TEST(CrashSafety, KilledMapBuildKeepsTheOldMapAndResumesToTheSameMap) {
  OBSCURA_REQUIRE_DATA();
  const testing::SmallFountain& scene = testing::small_fountain();
  const fs::path dir = testing::temp_dir("crash_safety_map");
  auto build_args = [&](const std::string& seed, const fs::path& out) {
    return std::vector<std::string>{testing::cli_path().string(), "-q", "map", "build", "--images",
                                    scene.images_dir.string(), "--model", scene.model_dir.string(),
                                    "--obfuscation", "canny", "--retrieval-set", "clusters=8", "--seed", seed,
                                    "--out", out.string()};
  };
  // The uninterrupted build, and an older map (another seed) at the path the trials use.
  const testing::KilledRun full = testing::run_and_kill_after(build_args("7", dir / "reference.obscura"), 600);
  ASSERT_FALSE(full.killed);
  ASSERT_EQ(full.exit_code, 0);
  const std::string expected = map_contents(dir / "reference.obscura");
  ASSERT_EQ(testing::run_and_kill_after(build_args("3", dir / "old.obscura"), 600).exit_code, 0);
  const std::string old_bytes = read_file(dir / "old.obscura");

  const fs::path out = dir / "map.obscura";
  const int trials = env_int("OBSCURA_CRASH_TRIALS", 3);
  Random random(static_cast<uint64_t>(env_int("OBSCURA_CRASH_SEED", 1)));
  int killed = 0, killed_with_partial = 0, finished = 0;
  for (int trial = 0; trial < trials; ++trial) {
    write_file_atomic(out, old_bytes);
    for (const char* suffix : {".partial", ".partial-journal", ".partial-wal", ".partial-shm"}) {
      fs::remove(out.string() + suffix);
    }
    // Uniform over the uninterrupted build's duration (and a little past it).
    const double at = full.seconds * 1.1 * static_cast<double>(random.uniform_index(1000)) / 1000.0;
    const testing::KilledRun run = testing::run_and_kill_after(build_args("7", out), at);
    SCOPED_TRACE(fmt::format("trial {}: killed after {:.3f} s", trial, at));
    if (run.killed) {
      ++killed;
      killed_with_partial += fs::exists(out.string() + ".partial");
      const std::string now = read_file(out);
      // Killed before its final rename: the old map; after it: the complete new one.
      if (now != old_bytes) {
        EXPECT_EQ(map_contents(out), expected);
      }
    } else {
      ++finished;
      EXPECT_EQ(run.exit_code, 0);
    }
    const testing::KilledRun resumed = testing::run_and_kill_after(build_args("7", out), 600);
    ASSERT_EQ(resumed.exit_code, 0);
    EXPECT_EQ(map_contents(out), expected);
    EXPECT_FALSE(fs::exists(out.string() + ".partial"));
  }
  std::printf("map build crash safety: %d trials (seed %d), %d killed (%d with a partial build to resume), %d "
              "finished before the kill; uninterrupted build %.2f s\n",
              trials, env_int("OBSCURA_CRASH_SEED", 1), killed, killed_with_partial, finished, full.seconds);
}

}  // namespace
}  // namespace obscura
