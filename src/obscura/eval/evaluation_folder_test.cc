// An evaluation's output folder is replaced as one unit, and image names with spaces
// survive the round trip through results.txt that `eval merge` reads.

#include <gtest/gtest.h>

#include "obscura/eval/evaluation.h"
#include "obscura/eval/evaluation_output.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

EvaluatedQuery localized_query(const std::string& name, double error) {
  EvaluatedQuery result;
  const Rigid3d truth;
  const Rigid3d estimate = Rigid3d::from_center(Eigen::Matrix3d::Identity(), Eigen::Vector3d(error, 0, 0));
  result.outcome = make_outcome(name, &estimate, truth, 10.0);
  result.estimate = estimate;
  result.details = {{"inliers", 50}, {"unrefined_error", {{"position_error_m", 0.5}, {"orientation_error_deg", 1}}}};
  return result;
}

TEST(EvaluationFolder, NamesWithSpacesSurviveWriteReadAndMerge) {
  const fs::path dir = testing::temp_dir("eval_folder_spaces");
  EvaluationOutput shard0, shard1;
  shard0.config = {{"thresholds", "0.05,1"}, {"shard", "0/2"}};
  shard1.config = {{"thresholds", "0.05,1"}, {"shard", "1/2"}};
  shard0.queries = {localized_query("a b.jpg", 0.01)};
  shard1.queries = {localized_query("c.jpg", 0.02)};
  write_evaluation_folder(dir / "s0", shard0);
  write_evaluation_folder(dir / "s1", shard1);
  const EvaluationOutput merged = merge_evaluations({read_evaluation(dir / "s0"), read_evaluation(dir / "s1")});
  ASSERT_EQ(merged.queries.size(), 2u);
  EXPECT_EQ(merged.queries[0].outcome.name, "a b.jpg");
  ASSERT_TRUE(merged.queries[0].estimate);
  EXPECT_NEAR(merged.queries[0].outcome.position_error_m, 0.01, 1e-12);
}

TEST(EvaluationFolder, ASecondRunLeavesNoFileOfTheFirstAndKeepsTheMap) {
  const fs::path dir = testing::temp_dir("eval_folder_replace") / "out";
  EvaluationOutput first;
  first.config = {{"thresholds", "0.05,1"}, {"run", 1}};
  first.queries = {localized_query("a.jpg", 0.01)};  // has unrefined errors: refinement.json
  write_evaluation_folder(dir, first);
  ASSERT_TRUE(fs::exists(dir / "refinement.json"));
  write_file_atomic(dir / "map.obscura", "map bytes");

  EvaluationOutput second;
  second.config = {{"thresholds", "0.05,1"}, {"run", 2}};
  second.queries = {localized_query("a.jpg", 0.03)};
  second.queries[0].details.erase("unrefined_error");  // no refinement.json this time
  write_evaluation_folder(dir, second);
  EXPECT_FALSE(fs::exists(dir / "refinement.json"));
  EXPECT_EQ(nlohmann::json::parse(read_file(dir / "metrics.json"))["config"]["run"], 2);
  EXPECT_TRUE(fs::exists(dir / "report.html"));
  EXPECT_EQ(read_file(dir / "map.obscura"), "map bytes");
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

}  // namespace
}  // namespace obscura
