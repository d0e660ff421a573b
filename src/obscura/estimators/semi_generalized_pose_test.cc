#include "obscura/estimators/semi_generalized_pose.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "obscura/estimators/synthetic_scene_test_util.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

using testing::make_scene;
using testing::make_views;

void expect_pose_near(const PoseEstimate& estimate, const PoseMatrix& truth, double max_position, double max_angle_deg) {
  ASSERT_TRUE(estimate.success) << estimate.failure_reason;
  EXPECT_LT(center_distance(estimate.cam_from_world, truth.to_rigid()), max_position);
  EXPECT_LT(rotation_distance_deg(estimate.cam_from_world, truth.to_rigid()), max_angle_deg);
}

TEST(SemiGeneralizedPose, ExactMatchesWithTenReferencesGiveThePoseWithin1mmAnd001Degrees) {
  for (const QueryScale scale : {QueryScale::kConsensus, QueryScale::kSampled}) {
    SCOPED_TRACE(query_scale_name(scale));
    Random random(1);
    SemiGeneralizedPoseOptions options;
    options.scale = scale;
    for (int trial = 0; trial < 5; ++trial) {
      const testing::SyntheticScene scene = make_scene(random, 10, 1500);
      const std::vector<ReferenceView> views = make_views(random, scene, 100, 0, 0);
      const PoseEstimate estimate = estimate_semi_generalized_pose(scene.camera, views, options);
      expect_pose_near(estimate, scene.query_from_world, 1e-3, 0.01);
      ASSERT_EQ(estimate.inliers.size(), views.size());
    }
  }
}

// One reference shares the scene with the query (20 % outliers), the five others mostly
// do not (90 %), as where the nearest reference is the only good one. A sample's five
// matches with the good reference are all inliers about once in 18 draws; a sampled
// sixth match with another reference is an inlier only once in 10 more, so with 100
// samples E5+1 finds the pose in about 40 % of runs, while the scale the other
// references' matches agree on is found whenever the five are inliers. Found: within the
// bounds of the noisy test above (the random matches that fall within the threshold of
// the true epipolar lines pull the structureless pose a few centimetres off).
TEST(SemiGeneralizedPose, TheScaleByConsensusSucceedsWhereOtherReferencesAreMostlyOutliers) {
  Random random(11);
  int found[2] = {0, 0};
  for (int trial = 0; trial < 10; ++trial) {
    const testing::SyntheticScene scene = make_scene(random, 6, 1500);
    std::vector<ReferenceView> views = make_views(random, scene, 100, 0, 0);
    for (size_t v = 0; v < views.size(); ++v) {
      const double outliers = v == 0 ? 0.2 : 0.9;
      for (size_t m = 0; m < views[v].query_points.size(); ++m) {
        if (random.uniform() >= outliers) continue;
        views[v].query_points[m] = testing::random_pixel(random, scene.camera);
        views[v].reference_points[m] = testing::random_pixel(random, scene.camera);
      }
    }
    for (const QueryScale scale : {QueryScale::kConsensus, QueryScale::kSampled}) {
      SemiGeneralizedPoseOptions options;
      options.scale = scale;
      options.ransac.seed = trial;
      options.ransac.min_iterations = 100;
      options.ransac.max_iterations = 100;
      const PoseEstimate estimate = estimate_semi_generalized_pose(scene.camera, views, options);
      const Rigid3d truth = scene.query_from_world.to_rigid();
      found[scale == QueryScale::kSampled] += estimate.success && center_distance(estimate.cam_from_world, truth) < 0.5 &&
                                              rotation_distance_deg(estimate.cam_from_world, truth) < 2;
    }
  }
  EXPECT_GE(found[0], 9);
  EXPECT_LE(found[1], 7);
}

// Structureless pose is weaker than absolute pose: with 1 px noise on both sides of
// every match, the optimum of the Sampson cost itself lies a few centimetres and ~0.1°
// from the truth in this 10 m scene (it scores lower than the true pose). Bounds: each
// run within 50 cm / 2°, the median within 10 cm / 0.5°.
TEST(SemiGeneralizedPose, NoiseAndOutliersStayWithinStatedTolerances) {
  Random random(2);
  std::vector<double> positions, angles;
  for (const double outliers : {0.0, 0.4, 0.7}) {
    for (int trial = 0; trial < 3; ++trial) {
      const testing::SyntheticScene scene = make_scene(random, 10, 1500);
      const std::vector<ReferenceView> views = make_views(random, scene, 100, 1.0, outliers);
      SemiGeneralizedPoseOptions options;
      options.ransac.seed = trial;
      const PoseEstimate estimate = estimate_semi_generalized_pose(scene.camera, views, options);
      expect_pose_near(estimate, scene.query_from_world, 0.50, 2.0);
      positions.push_back(center_distance(estimate.cam_from_world, scene.query_from_world.to_rigid()));
      angles.push_back(rotation_distance_deg(estimate.cam_from_world, scene.query_from_world.to_rigid()));
    }
  }
  std::nth_element(positions.begin(), positions.begin() + positions.size() / 2, positions.end());
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
  EXPECT_LT(positions[positions.size() / 2], 0.10);
  EXPECT_LT(angles[angles.size() / 2], 0.5);
}

// Refinement alone (as segment-centroid matches use it): a pose a few centimetres and a
// fraction of a degree off converges to the truth on exact matches; matches far off at
// the start are left out, and with fewer than six usable matches the pose stays.
TEST(SemiGeneralizedPose, RefinementConvergesFromANearbyPose) {
  Random random(6);
  const testing::SyntheticScene scene = make_scene(random, 4, 800);
  std::vector<ReferenceView> views = make_views(random, scene, 12, 0, 0);
  const Rigid3d truth = scene.query_from_world.to_rigid();
  const Rigid3d start(Eigen::AngleAxisd(0.002, Eigen::Vector3d::UnitY()) * truth.rotation,
                      truth.translation + Eigen::Vector3d(0.01, -0.005, 0.008));
  views[0].query_points[0] += Eigen::Vector2d(60, -40);  // an outlier, rejected at the start pose
  const PoseEstimate refined = refine_semi_generalized_pose(scene.camera, views, start, 4.0);
  ASSERT_TRUE(refined.success);
  EXPECT_LT(center_distance(refined.cam_from_world, truth), 1e-4);
  EXPECT_LT(rotation_distance_deg(refined.cam_from_world, truth), 1e-3);
  EXPECT_FALSE(refined.inliers[0][0]);
  EXPECT_EQ(refined.num_inliers, 4 * 12 - 1);

  std::vector<ReferenceView> few = views;
  for (ReferenceView& view : few) {
    view.query_points.resize(1);
    view.reference_points.resize(1);
    view.scores.clear();
  }
  const PoseEstimate unchanged = refine_semi_generalized_pose(scene.camera, few, start, 4.0);
  EXPECT_LT(center_distance(unchanged.cam_from_world, start), 1e-12);
  EXPECT_THROW(refine_semi_generalized_pose(scene.camera, views, start, 0.0), Error);
}

TEST(SemiGeneralizedPose, DegenerateInputFailsWithAReason) {
  Random random(3);
  const testing::SyntheticScene scene = make_scene(random, 3, 1000);
  const std::vector<ReferenceView> views = make_views(random, scene, 50, 0, 0);
  const SemiGeneralizedPoseOptions options;

  PoseEstimate estimate = estimate_semi_generalized_pose(scene.camera, {views[0]}, options);
  EXPECT_FALSE(estimate.success);
  EXPECT_NE(estimate.failure_reason.find("only one reference view"), std::string::npos) << estimate.failure_reason;

  std::vector<ReferenceView> few = views;
  for (ReferenceView& view : few) {
    view.query_points.resize(4);
    view.reference_points.resize(4);
  }
  estimate = estimate_semi_generalized_pose(scene.camera, few, options);
  EXPECT_FALSE(estimate.success);
  EXPECT_NE(estimate.failure_reason.find("no reference view has 5 matches"), std::string::npos) << estimate.failure_reason;

  std::vector<ReferenceView> same_center = views;
  for (ReferenceView& view : same_center) {
    view.cam_from_world = Rigid3d::from_center(view.cam_from_world.rotation_matrix(), Eigen::Vector3d(1, -10, 0));
  }
  estimate = estimate_semi_generalized_pose(scene.camera, same_center, options);
  EXPECT_FALSE(estimate.success);
  EXPECT_NE(estimate.failure_reason.find("share one camera centre"), std::string::npos) << estimate.failure_reason;

  std::vector<ReferenceView> nan = views;
  nan[1].reference_points[3].y() = std::nan("");
  estimate = estimate_semi_generalized_pose(scene.camera, nan, options);
  EXPECT_FALSE(estimate.success);
  EXPECT_NE(estimate.failure_reason.find("non-finite"), std::string::npos) << estimate.failure_reason;

  // Pure noise terminates with a failure.
  std::vector<ReferenceView> junk = views;
  for (ReferenceView& view : junk) {
    for (auto& p : view.query_points) p = testing::random_pixel(random, scene.camera);
  }
  SemiGeneralizedPoseOptions strict = options;
  strict.min_inliers = 40;
  strict.ransac.max_iterations = 1000;
  estimate = estimate_semi_generalized_pose(scene.camera, junk, strict);
  EXPECT_FALSE(estimate.success);

  std::vector<ReferenceView> mismatched = views;
  mismatched[0].reference_points.pop_back();
  EXPECT_THROW(estimate_semi_generalized_pose(scene.camera, mismatched, options), Error);
}

TEST(SemiGeneralizedPose, SameSeedSameResult) {
  Random random(4);
  const testing::SyntheticScene scene = make_scene(random, 5, 1000);
  const std::vector<ReferenceView> views = make_views(random, scene, 60, 1.0, 0.5);
  SemiGeneralizedPoseOptions options;
  options.ransac.seed = 9;
  const PoseEstimate a = estimate_semi_generalized_pose(scene.camera, views, options);
  const PoseEstimate b = estimate_semi_generalized_pose(scene.camera, views, options);
  ASSERT_TRUE(a.success) << a.failure_reason;
  EXPECT_EQ(a.cam_from_world.translation, b.cam_from_world.translation);
  EXPECT_EQ(a.inliers, b.inliers);
}

}  // namespace
}  // namespace obscura
