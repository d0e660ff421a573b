#include "obscura/eval/evaluation_output.h"

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

EvaluatedQuery query(const std::string& name, bool localized, double error) {
  EvaluatedQuery result;
  const Rigid3d truth;
  const Rigid3d estimate = Rigid3d::from_center(Eigen::Matrix3d::Identity(), Eigen::Vector3d(error, 0, 0));
  result.outcome = make_outcome(name, localized ? &estimate : nullptr, truth, 12.5);
  if (localized) result.estimate = estimate;
  result.reason = localized ? "" : "too few matches";
  result.details = {{"inliers", localized ? 100 : 0}};
  return result;
}

TEST(EvaluationOutput, MetricsHaveExactlyTheDocumentedKeys) {
  EvaluationOutput output;
  output.config = {{"thresholds", "0.05,1;0.25,2"}, {"solver", "lt"}};
  output.queries = {query("a.jpg", true, 0.01), query("b.jpg", false, 0)};
  const nlohmann::json metrics = metrics_json(output);
  std::vector<std::string> keys;
  for (const auto& [key, value] : metrics.items()) keys.push_back(key);
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(keys, (std::vector<std::string>{"config", "localized", "median_orientation_error_deg",
                                            "median_position_error_m", "per_query", "queries", "recall"}));
  EXPECT_EQ(metrics["recall"]["0.05m_1deg"], 0.5);
  EXPECT_EQ(metrics["localized"], 1);
  EXPECT_TRUE(metrics["per_query"][1]["position_error_m"].is_null());
}

TEST(EvaluationOutput, StageTimingsAreMediansOverTheQueriesThatHaveThem) {
  EvaluationOutput output;
  output.config = {{"thresholds", "0.05,1"}};
  output.queries = {query("a.jpg", true, 0.01), query("b.jpg", true, 0.01), query("c.jpg", false, 0),
                    query("d.jpg", false, 0), query("e.jpg", false, 0)};
  EXPECT_TRUE(stage_timings_json(output).is_null());
  const double extract[] = {300, 100, 200, 400};
  for (int q = 0; q < 4; ++q) {
    output.queries[q].details["timings_ms"] = {{"extract", extract[q]}, {"pose", q == 3 ? 1000.0 : 10.0}};
  }
  const nlohmann::json timings = stage_timings_json(output);
  EXPECT_EQ(timings["queries"], 4);
  EXPECT_DOUBLE_EQ(timings["median_ms"]["extract"].get<double>(), 250);  // an even count: the middle two
  EXPECT_DOUBLE_EQ(timings["median_ms"]["pose"].get<double>(), 10);      // one slow query moves no median
}

// The refinement comparison (refinement.json) covers every query; metrics.json keeps
// exactly its documented keys.
TEST(EvaluationOutput, RefinementIsComparedOverAllQueries) {
  EvaluationOutput output;
  output.config = {{"thresholds", "0.05,1;0.25,2"}};
  output.queries = {query("a.jpg", true, 0.01), query("b.jpg", false, 0), query("c.jpg", true, 0.02)};
  output.queries[0].details["unrefined_error"] = {{"position_error_m", 0.2}, {"orientation_error_deg", 0.1}};
  output.queries[0].details["refinement"] = {{"method", "segments"}, {"applied", true}};
  output.queries[2].details["unrefined_error"] = {{"position_error_m", 0.02}, {"orientation_error_deg", 0.0}};
  output.queries[2].details["refinement"] = {{"method", "segments"}, {"applied", false}};
  const nlohmann::json metrics = metrics_json(output);
  EXPECT_FALSE(metrics.contains("refinement"));
  EXPECT_TRUE(bandwidth_json(output).is_null());
  const nlohmann::json refinement = refinement_summary(output);
  EXPECT_EQ(refinement["method"], "segments");
  EXPECT_EQ(refinement["applied"], 1);
  EXPECT_EQ(refinement["with"]["queries"], 3);
  EXPECT_EQ(refinement["without"]["queries"], 3);
  EXPECT_EQ(refinement["with"]["recall"], metrics["recall"]);
  // Without the refinement a.jpg was 0.2 m off: one of three within 5 cm instead of two.
  EXPECT_NEAR(refinement["without"]["recall"]["0.05m_1deg"].get<double>(), 1.0 / 3, 1e-12);
  EXPECT_NEAR(refinement["with"]["recall"]["0.05m_1deg"].get<double>(), 2.0 / 3, 1e-12);
  EXPECT_EQ(refinement["without"]["localized"], 2);
  EXPECT_TRUE(refinement_summary(EvaluationOutput{output.config, {query("d.jpg", true, 0.0)}, nullptr}).is_null());
}

TEST(EvaluationOutput, ShardsMergeIntoTheWholeRun) {
  const auto dir = testing::temp_dir("eval_merge");
  EvaluationOutput shard0, shard1, whole;
  shard0.config = {{"thresholds", "0.05,1"}, {"shard", "0/2"}};
  shard1.config = {{"thresholds", "0.05,1"}, {"shard", "1/2"}};
  shard0.queries = {query("a.jpg", true, 0.01), query("c.jpg", false, 0)};
  shard1.queries = {query("b.jpg", true, 0.2)};
  write_evaluation(dir / "s0", shard0);
  write_evaluation(dir / "s1", shard1);
  const EvaluationOutput merged = merge_evaluations({read_evaluation(dir / "s0"), read_evaluation(dir / "s1")});
  ASSERT_EQ(merged.queries.size(), 3u);
  EXPECT_EQ(merged.queries[1].outcome.name, "b.jpg");
  EXPECT_EQ(merged.queries[2].reason, "too few matches");
  EXPECT_EQ(merged.queries[0].details["inliers"], 100);
  EXPECT_NEAR(merged.summary().recall[0], 1.0 / 3, 1e-12);
  EXPECT_FALSE(merged.config.contains("shard"));

  shard1.config["solver"] = "e5p1";
  EXPECT_THROW(merge_evaluations({shard0, shard1}), Error);
  EXPECT_THROW(merge_evaluations({shard0, shard0}), Error);
}

}  // namespace
}  // namespace obscura
