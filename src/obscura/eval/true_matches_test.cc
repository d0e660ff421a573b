#include "obscura/eval/true_matches.h"

#include <random>

#include <gtest/gtest.h>

namespace obscura {
namespace {

// Two cameras 1 m apart looking at points 4-8 m away; `correct` matches are projections of
// the same points, the rest pair each query projection with another point's projection.
struct TwoViews {
  Camera camera = Camera::parse("PINHOLE 1000 800 800 800 500 400");
  Rigid3d query = Rigid3d::from_center(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0));
  Rigid3d reference = Rigid3d::from_center(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 0.2, 0));

  InlierMatches matches(int correct, int wrong, uint32_t seed) const {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> x(-2.5, 2.5), y(-2, 2), z(4, 8);
    const auto in_view = [&](const Rigid3d& pose, const Eigen::Vector3d& point) { return camera.project(pose * point); };
    InlierMatches out;
    for (int i = 0; i < correct + wrong; ++i) {
      const Eigen::Vector3d point(x(rng), y(rng), z(rng));
      const Eigen::Vector3d other(x(rng), y(rng), z(rng));
      out.emplace_back(in_view(query, point), in_view(reference, i < correct ? point : other));
    }
    return out;
  }
};

TEST(TrueMatches, CountsTheMatchesOfTheTrueGeometryAndWhatChanceGives) {
  const TwoViews views;
  const InlierMatches matches = views.matches(40, 160, 7);
  const auto judged = true_matches(views.camera, views.query, views.camera, views.reference, matches, 2.0);
  ASSERT_TRUE(judged);
  // Every correct match agrees, and a wrong one only where it falls on its epipolar line
  // by chance, which the shuffled pairings measure.
  EXPECT_GE(judged->agreeing, 40);
  EXPECT_LE(judged->agreeing, 40 + 12);
  EXPECT_LT(judged->by_chance, 12);
  EXPECT_GT(judged->beyond_chance(), 30);

  // Nothing but wrong matches: what agrees is chance, and chance says so.
  const auto wrong = true_matches(views.camera, views.query, views.camera, views.reference,
                                  views.matches(0, 200, 8), 2.0);
  ASSERT_TRUE(wrong);
  EXPECT_LT(std::abs(wrong->beyond_chance()), 6) << wrong->agreeing << " " << wrong->by_chance;

  // Judged by another camera's pose, the correct matches no longer agree.
  const Rigid3d elsewhere = Rigid3d::from_center(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 1, 0.5));
  const auto misjudged = true_matches(views.camera, views.query, views.camera, elsewhere, matches, 2.0);
  ASSERT_TRUE(misjudged);
  EXPECT_LT(misjudged->agreeing, 20);

  // No epipolar geometry at one centre; too few matches to shuffle have no chance level.
  EXPECT_FALSE(true_matches(views.camera, views.query, views.camera, views.query, matches, 2.0));
  const auto one = true_matches(views.camera, views.query, views.camera, views.reference, views.matches(1, 0, 9), 2.0);
  ASSERT_TRUE(one);
  EXPECT_EQ(one->agreeing, 1);
  EXPECT_EQ(one->by_chance, 0);
}

nlohmann::json reference(int agreeing, double chance) {
  return {{"true_matches", agreeing}, {"chance_matches", chance}};
}

TEST(MatchingSummary, AQueryFailsWhenNoReferenceHoldsTheInliersAPoseNeeds) {
  const std::vector<RecallThreshold> thresholds = parse_thresholds("0.05,1;0.25,2");
  const Rigid3d truth;
  const Rigid3d off_10cm(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1, 0, 0));
  std::vector<QueryOutcome> outcomes = {make_outcome("strong", &truth, truth, 0),
                                        make_outcome("thin", &off_10cm, truth, 0),
                                        make_outcome("chance", nullptr, truth, 0),
                                        make_outcome("unjudged", nullptr, truth, 0)};
  outcomes.push_back(make_outcome("rejected", nullptr, truth, 0));
  std::vector<nlohmann::json> details = {
      {{"true_matches", 45}, {"references", {reference(40, 3), reference(5, 2)}}},
      // 19 beyond chance in all, but 9 and 10 per reference: spread too thin.
      {{"true_matches", 22}, {"references", {reference(10, 1), reference(12, 2)}}},
      {{"true_matches", 14}, {"references", {reference(14, 13.5)}}},
      {{"inliers", 3}},
      // Matchable, not localized: the check rejected a pose 3 cm and 0.5° off.
      {{"true_matches", 30},
       {"references", {reference(30, 2)}},
       {"rejected_pose_error", {{"position_error_m", 0.03}, {"orientation_error_deg", 0.5}}}}};
  const nlohmann::json summary = matching_summary(outcomes, details, thresholds, 12, 2.0);
  EXPECT_EQ(summary["queries"], 4);
  EXPECT_EQ(summary["matching_failures"], (nlohmann::json{"thin", "chance"}));
  EXPECT_NEAR(summary["matchable_share"].get<double>(), 2.0 / 4, 1e-12);
  EXPECT_EQ(summary["matchable_rejected"]["0.05m_1deg"], 1);
  EXPECT_EQ(summary["matchable_rejected"]["0.25m_2deg"], 1);
  // "thin" was localized 10 cm off: within (25 cm, 2°), not within (5 cm, 1°).
  EXPECT_EQ(summary["failures_localized"]["0.05m_1deg"], 0);
  EXPECT_EQ(summary["failures_localized"]["0.25m_2deg"], 1);
  // "strong" is matchable and was localized on the spot.
  EXPECT_EQ(summary["matchable_localized"]["0.05m_1deg"], 1);
  EXPECT_EQ(summary["matchable_localized"]["0.25m_2deg"], 1);
  EXPECT_EQ(summary["min_inliers"], 12);
  EXPECT_DOUBLE_EQ(best_reference_beyond_chance(details[0]).value(), 37);
  EXPECT_FALSE(best_reference_beyond_chance(details[3]));

  const auto table = matching_table(summary);
  ASSERT_TRUE(table);
  EXPECT_EQ(table->rows[0][1], "2 / 4");
  EXPECT_EQ(table->rows[1][1], "2 / 4");
  EXPECT_EQ(table->rows[2][1], "1 / 2");
  EXPECT_TRUE(matching_summary(outcomes, {{{"inliers", 3}}}, thresholds, 12, 2.0).is_null());
  EXPECT_FALSE(matching_table(nullptr));
}

}  // namespace
}  // namespace obscura
