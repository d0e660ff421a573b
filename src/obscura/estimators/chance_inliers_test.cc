#include "obscura/estimators/chance_inliers.h"

#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "obscura/util/error.h"

namespace obscura {
namespace {

TEST(ChanceInliers, MatchesTheNumberOfFalseAlarmsWorkedByHand) {
  // n = 10, sample 3, p = 0.01: NFA(4) = 7 * 210 * 4 * 0.01 = 58.8,
  // NFA(5) = 7 * 252 * 10 * 1e-4 = 1.76, NFA(6) = 7 * 210 * 20 * 1e-6 = 0.029.
  EXPECT_EQ(fewest_inliers_beyond_chance(10, 3, 0.01), 6);
  // p = 0.001: NFA(5) = 0.018.
  EXPECT_EQ(fewest_inliers_beyond_chance(10, 3, 0.001), 5);
}

TEST(ChanceInliers, AP3PPoseOnAFewDozenPointsNeedsTwoInliersBeyondItsSample) {
  // A 4 px threshold in a 1024 x 768 image: p = 6.4e-5. With 17 points,
  // NFA(4) = 14 * 2380 * 4 * p = 8.5 and NFA(5) = 14 * 6188 * 10 * p^2 = 0.0035.
  const double p = reprojection_inlier_probability(4.0, 1024, 768);
  EXPECT_NEAR(p, std::numbers::pi * 16 / (1024.0 * 768), 1e-15);
  EXPECT_EQ(fewest_inliers_beyond_chance(17, 3, p), 5);
  EXPECT_EQ(fewest_inliers_beyond_chance(22, 3, p), 5);
  // With a hundred points, five inliers happen by chance (NFA(5) = 300).
  EXPECT_EQ(fewest_inliers_beyond_chance(100, 3, p), 6);
}

TEST(ChanceInliers, MoreCorrespondencesOrLooserThresholdsNeverNeedFewerInliers) {
  int previous = 0;
  for (const int n : {10, 30, 100, 300, 1000, 3000}) {
    const int needed = fewest_inliers_beyond_chance(n, 6, 0.003);
    EXPECT_GE(needed, previous) << n;
    previous = needed;
  }
  previous = 0;
  for (const double p : {1e-5, 1e-4, 1e-3, 1e-2, 1e-1}) {
    const int needed = fewest_inliers_beyond_chance(200, 6, p);
    EXPECT_GE(needed, previous) << p;
    previous = needed;
  }
  EXPECT_GT(previous, 7);
}

TEST(ChanceInliers, AnswersOneMoreThanTheCorrespondencesWhenNoModelIsBeyondChance) {
  EXPECT_EQ(fewest_inliers_beyond_chance(10, 3, 1.0), 11);
  EXPECT_EQ(fewest_inliers_beyond_chance(3, 3, 0.5), 4);  // nothing beyond the sample to count
  EXPECT_EQ(reprojection_inlier_probability(1000.0, 10, 10), 1.0);
}

TEST(ChanceInliers, RejectsInvalidArgumentsNamingThem) {
  auto message = [](auto call) {
    try {
      call();
    } catch (const Error& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] { fewest_inliers_beyond_chance(0, 3, 0.1); }).find("num_correspondences"), std::string::npos);
  EXPECT_NE(message([] { fewest_inliers_beyond_chance(10, 0, 0.1); }).find("sample_size"), std::string::npos);
  EXPECT_NE(message([] { fewest_inliers_beyond_chance(10, 3, 0.0); }).find("inlier_probability"), std::string::npos);
  EXPECT_NE(message([] { reprojection_inlier_probability(0.0, 10, 10); }).find("max_error_px"), std::string::npos);
  EXPECT_NE(message([] { reprojection_inlier_probability(4.0, 0, 10); }).find("image size"), std::string::npos);
}

}  // namespace
}  // namespace obscura
