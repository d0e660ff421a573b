#include "obscura/eval/retrieval_accuracy.h"

#include <gtest/gtest.h>

namespace obscura {
namespace {

Rigid3d at(double x) { return Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-x, 0, 0)); }

TEST(RetrievalAccuracy, RanksTheReferenceWithTheNearestCentre) {
  const std::vector<PosedName> references = {{"a", at(5)}, {"b", at(1.5)}, {"c", at(-1)}};
  const auto nearest = nearest_reference(at(1), references, {"a", "c", "b"});
  ASSERT_TRUE(nearest);
  EXPECT_EQ(nearest->name, "b");
  EXPECT_NEAR(nearest->distance, 0.5, 1e-12);
  EXPECT_EQ(nearest->rank, 3);
  EXPECT_EQ(nearest_reference(at(1), references, {"a", "c"})->rank, 0);
  EXPECT_FALSE(nearest_reference(at(1), {}, {"a"}));
}

TEST(RetrievalAccuracy, SummarisesTheRanksOfTheQueriesThatHaveOne) {
  std::vector<nlohmann::json> details = {{{"nearest_reference_rank", 1}}, {{"nearest_reference_rank", 3}},
                                         {{"nearest_reference_rank", 4}}, {{"nearest_reference_rank", 0}},
                                         {{"inliers", 7}}};
  const nlohmann::json summary = retrieval_accuracy(details);
  EXPECT_EQ(summary["queries"], 4);
  EXPECT_EQ(summary["nearest_in_top1"], 1);
  EXPECT_EQ(summary["nearest_in_top3"], 2);
  EXPECT_EQ(summary["nearest_retrieved"], 3);
  EXPECT_DOUBLE_EQ(summary["top3_rate"].get<double>(), 0.5);
  const auto table = retrieval_table(summary);
  ASSERT_TRUE(table);
  EXPECT_EQ(table->rows[1][1], "2 / 4 (50 %)");
  EXPECT_TRUE(retrieval_accuracy({{{"inliers", 7}}}).is_null());
  EXPECT_FALSE(retrieval_table(nullptr));
}

}  // namespace
}  // namespace obscura
