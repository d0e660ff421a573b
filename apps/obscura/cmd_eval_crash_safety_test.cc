// `obscura eval` SIGKILLed at random points while it replaces an earlier run's output: the
// folder always holds one complete run (every file from the same run, none half-written,
// no temporary files), and a rerun completes it. OBSCURA_CRASH_TRIALS (default 3) and
// OBSCURA_CRASH_SEED (default 1) set the trials; scripts/crash_safety.sh runs the long variant.

#include <cstdlib>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_support.h"
#include "obscura/testing/process.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using testing::env_int;

// What identifies one run's output, from every file of it; throws when a file is missing
// or does not parse (a half-written file).
struct RunOutput {
  std::string solver;  // from metrics.json's config
  std::string fingerprint;
};

RunOutput read_run(const fs::path& out) {
  const nlohmann::json metrics = nlohmann::json::parse(read_file(out / "metrics.json"));
  const nlohmann::json details = nlohmann::json::parse(read_file(out / "details.json"));
  RunOutput run;
  run.solver = metrics.at("config").at("localize").at("solver").get<std::string>();
  run.fingerprint = read_file(out / "results.txt");
  for (const nlohmann::json& query : metrics.at("per_query")) {
    run.fingerprint += query.at("name").dump() + query.at("localized").dump() + query.value("position_error_m", nlohmann::json()).dump();
  }
  for (const nlohmann::json& query : details) run.fingerprint += query.at("name").dump() + query.at("reason").dump();
  const std::string report = read_file(out / "report.html");
  if (report.find(run.solver + " solver") == std::string::npos) run.fingerprint += " report.html of another run";
  return run;
}

std::vector<std::string> temporary_files(const fs::path& out) {
  std::vector<std::string> found;
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    const std::string name = entry.path().filename().string();
    if (name.find(".tmp") != std::string::npos || name.find(".staging-") != std::string::npos) found.push_back(name);
  }
  for (const auto& entry : fs::directory_iterator(out.parent_path())) {
    if (entry.path().filename().string().find(".staging-") != std::string::npos) found.push_back(entry.path());
  }
  return found;
}

TEST(CrashSafety, KilledEvalLeavesOneCompleteRunNeverAMix) {
  OBSCURA_REQUIRE_DATA();
  const testing::SmallFountain& scene = testing::small_fountain();
  const fs::path out = testing::temp_dir("crash_safety_eval") / "out";
  auto eval_args = [&](const std::string& solver) {
    return std::vector<std::string>{testing::cli_path().string(), "-q", "eval", "--images", scene.images_dir.string(),
                                    "--model", scene.model_dir.string(), "--obfuscation", "original",
                                    "--retrieval-set", "clusters=8", "--examples", "1", "--solver", solver,
                                    "--out", out.string()};
  };
  // Both complete runs once (the first also builds the map both share in --out).
  std::map<std::string, std::string> expected;
  double seconds = 0;
  for (const std::string solver : {"lt", "e5p1", "lt"}) {
    const testing::KilledRun run = testing::run_and_kill_after(eval_args(solver), 600);
    ASSERT_EQ(run.exit_code, 0) << solver;
    seconds = run.seconds;  // the last: with the map already built
    expected[solver] = read_run(out).fingerprint;
  }
  ASSERT_NE(expected["lt"], expected["e5p1"]);

  const int trials = env_int("OBSCURA_CRASH_TRIALS", 3);
  Random random(static_cast<uint64_t>(env_int("OBSCURA_CRASH_SEED", 1)));
  std::string previous = "lt";
  int old_kept = 0, new_complete = 0, finished = 0;
  for (int trial = 0; trial < trials; ++trial) {
    const std::string next = previous == "lt" ? "e5p1" : "lt";
    const double at = seconds * 1.1 * static_cast<double>(random.uniform_index(1000)) / 1000.0;
    SCOPED_TRACE(fmt::format("trial {}: {} over {}, killed after {:.3f} s", trial, next, previous, at));
    const testing::KilledRun run = testing::run_and_kill_after(eval_args(next), at);
    RunOutput now;
    ASSERT_NO_THROW(now = read_run(out));
    ASSERT_TRUE(now.solver == previous || now.solver == next) << now.solver;
    EXPECT_EQ(now.fingerprint, expected[now.solver]);  // every file from that one run
    if (!run.killed) {
      ++finished;
    } else {
      (now.solver == previous ? old_kept : new_complete) += 1;
    }
    const testing::KilledRun rerun = testing::run_and_kill_after(eval_args(next), 600);
    ASSERT_EQ(rerun.exit_code, 0);
    EXPECT_EQ(read_run(out).fingerprint, expected[next]);
    EXPECT_EQ(temporary_files(out), std::vector<std::string>{});
    previous = next;
  }
  std::printf("eval crash safety: %d trials (seed %d): killed with the previous run intact %d, killed after the "
              "new run was complete %d, finished before the kill %d; one eval %.2f s\n",
              trials, env_int("OBSCURA_CRASH_SEED", 1), old_kept, new_complete, finished, seconds);
}

}  // namespace
}  // namespace obscura
