#include "obscura/localization/pose_confidence.h"

#include <cmath>

#include <gtest/gtest.h>

namespace obscura {
namespace {

PoseHypothesis pose_with(int checked, int agreeing, std::vector<int> inliers_per_reference) {
  PoseHypothesis pose;
  pose.localized = true;
  pose.num_tracks_checked = checked;
  pose.num_tracks_agreeing = agreeing;
  for (int n : inliers_per_reference) pose.inlier_matches.emplace_back(n);
  return pose;
}

TEST(PoseConfidence, IsTheProductOfAgreementSupportAndSpread) {
  TrackCheckOptions check;
  check.min_tracks = 10;
  // Two references used evenly: spread 1; 100 of 200 points agree.
  const double expected = 0.5 * (1.0 - std::exp(-100.0 / 20.0));
  EXPECT_NEAR(pose_confidence(pose_with(200, 100, {50, 50}), check), expected, 1e-12);
}

TEST(PoseConfidence, FallsWhereWrongPosesWereSeen) {
  const TrackCheckOptions check;
  const double good = pose_confidence(pose_with(200, 160, {120, 60, 30}), check);
  EXPECT_GT(good, 0.7);
  EXPECT_LE(good, 1.0);
  // Fewer of the same points agree.
  EXPECT_LT(pose_confidence(pose_with(200, 90, {120, 60, 30}), check), good);
  // A handful of points, all agreeing.
  EXPECT_LT(pose_confidence(pose_with(12, 12, {120, 60, 30}), check), good);
  // Inliers almost all in one reference (an end-of-path query).
  EXPECT_LT(pose_confidence(pose_with(200, 160, {200, 5, 2}), check), 0.2);
  EXPECT_EQ(pose_confidence(pose_with(200, 160, {200}), check), 0.0);
}

TEST(PoseConfidence, CountsOnlyThePointsThatPlaceThePoseAsSupport) {
  TrackCheckOptions check;
  check.min_tracks = 10;
  PoseHypothesis placed = pose_with(200, 100, {50, 50});
  placed.num_tracks_placing = 100;
  EXPECT_DOUBLE_EQ(pose_confidence(placed, check), pose_confidence(pose_with(200, 100, {50, 50}), check));
  // A street pose that only the points far down the street agree with.
  PoseHypothesis unplaced = placed;
  unplaced.num_tracks_placing = 12;
  EXPECT_NEAR(pose_confidence(unplaced, check), 0.5 * (1.0 - std::exp(-12.0 / 20.0)), 1e-12);
  EXPECT_LT(pose_confidence(unplaced, check), 0.5 * pose_confidence(placed, check));
}

TEST(PoseConfidence, IsZeroWithoutAPoseOrWithoutCheckedPoints) {
  const TrackCheckOptions check;
  PoseHypothesis rejected = pose_with(200, 160, {50, 50});
  rejected.localized = false;
  EXPECT_EQ(pose_confidence(rejected, check), 0.0);
  EXPECT_EQ(pose_confidence(pose_with(0, 0, {50, 50}), check), 0.0);
}

}  // namespace
}  // namespace obscura
