#include "obscura/localization/joint_refinement.h"

#include <gtest/gtest.h>

#include "obscura/estimators/synthetic_scene_test_util.h"
#include "obscura/geometry/triangulation.h"
#include "obscura/localization/lt_localization.h"

namespace obscura {
namespace {

using testing::SyntheticScene;

// What a query of `scene` rests on, observed with `noise` px in every image: the first
// `num_points` scene points as query points seen by three references and triangulated
// from them, and every other point as one match with one reference.
struct Observed {
  std::vector<QueryPoint3D> points;
  std::vector<InlierMatches> matches;
};

Observed observe(const SyntheticScene& scene, int num_points, double noise, Random& random) {
  Observed observed;
  observed.matches.resize(scene.references.size());
  const auto noisy = [&](const PoseMatrix& pose, const Eigen::Vector3d& X, Eigen::Vector2d* pixel) {
    if (!testing::project_in_image(scene.camera, pose, X, pixel)) return false;
    *pixel += noise * Eigen::Vector2d(random.normal(), random.normal());
    return true;
  };
  for (size_t i = 0; i < scene.points.size(); ++i) {
    const Eigen::Vector3d& X = scene.points[i];
    Eigen::Vector2d query;
    if (!noisy(scene.query_from_world, X, &query)) continue;
    if (static_cast<int>(observed.points.size()) < num_points) {
      QueryPoint3D point;
      point.query_point = query;
      std::vector<TriangulationView> views;
      for (int r = 0; r < 3; ++r) {
        Eigen::Vector2d pixel;
        if (!noisy(scene.references[r], X, &pixel)) break;
        point.references.push_back(r);
        point.reference_points.push_back(pixel);
        views.push_back({scene.references[r].to_rigid(), &scene.camera, pixel});
      }
      if (views.size() < 3) continue;
      const TriangulatedPoint triangulated = triangulate_point(views, {});
      if (!triangulated.success()) continue;
      point.point = triangulated.point;
      observed.points.push_back(point);
      continue;
    }
    const size_t r = i % scene.references.size();
    Eigen::Vector2d pixel;
    if (noisy(scene.references[r], X, &pixel)) observed.matches[r].emplace_back(query, pixel);
  }
  return observed;
}

std::vector<PosedReference> posed(const SyntheticScene& scene) {
  std::vector<PosedReference> references;
  for (const PoseMatrix& pose : scene.references) references.push_back({&scene.camera, pose.to_rigid()});
  return references;
}

// The pipeline's pose before the refinement: P3P LO-RANSAC on the points alone.
Rigid3d pose_from_points(const std::vector<QueryPoint3D>& points, const Camera& camera, uint64_t seed) {
  LocalizeOptions options;
  options.ransac.seed = seed;
  const PoseEstimate estimate = estimate_pose_from_points(camera, points, options, options.min_inliers);
  EXPECT_TRUE(estimate.success) << estimate.failure_reason;
  return estimate.cam_from_world;
}

TEST(JointRefinement, TheOtherMatchesMakeThePoseOfFewPointsMorePrecise) {
  Random random(21);
  const SyntheticScene scene = testing::make_scene(random, 6, 600);
  const Rigid3d truth = scene.query_from_world.to_rigid();
  const int trials = 100;
  double points_only = 0, joint = 0;
  int num_matches = 0;
  for (int trial = 0; trial < trials; ++trial) {
    const Observed observed = observe(scene, 30, 0.8, random);
    const Rigid3d initial = pose_from_points(observed.points, scene.camera, trial);
    const JointRefinement refined =
        refine_on_points_and_matches(scene.camera, initial, observed.points, observed.matches, posed(scene), {});
    // P3P's pose reprojects (nearly) all the points within 4 px.
    EXPECT_GE(refined.points.size(), 0.85 * observed.points.size());
    num_matches += static_cast<int>(refined.matches.size());
    points_only += (initial.center() - truth.center()).squaredNorm() / trials;
    joint += (refined.cam_from_world.center() - truth.center()).squaredNorm() / trials;
  }
  // Some 500 matches within 2 px beside 30 points.
  EXPECT_GT(num_matches / trials, 400);
  // The centre's mean squared error falls to under half.
  EXPECT_LT(joint, 0.5 * points_only) << joint << " " << points_only;
}

TEST(JointRefinement, CountsNoObservationTwiceAndUsesOnlyWhatAgreesWithThePose) {
  Random random(5);
  const SyntheticScene scene = testing::make_scene(random, 4, 300);
  const Rigid3d truth = scene.query_from_world.to_rigid();
  // Little noise: every true match lies well within 2 px of its epipolar line.
  Observed observed = observe(scene, 30, 0.3, random);
  const size_t matches_before = observed.matches[0].size();
  // A point 20 px from where the pose puts it is not used.
  const Eigen::Vector2d off(0, 20);
  observed.points.back().query_point += off;
  // The other points' own observations in reference 0, given again as matches, are left out.
  for (size_t p = 0; p + 1 < observed.points.size(); ++p) {
    observed.matches[0].emplace_back(observed.points[p].query_point, observed.points[p].reference_points[0]);
  }
  // Nor is a match 20 px off its epipolar line.
  observed.matches[1].emplace_back(observed.matches[1][0].first, observed.matches[1][0].second + off);
  const JointRefinement refined =
      refine_on_points_and_matches(scene.camera, truth, observed.points, observed.matches, posed(scene), {});
  EXPECT_EQ(refined.points.size(), observed.points.size() - 1);
  size_t in_reference_0 = 0, in_reference_1 = 0;
  for (const EpipolarMatch& match : refined.matches) {
    in_reference_0 += match.reference == 0;
    in_reference_1 += match.reference == 1;
  }
  EXPECT_EQ(in_reference_0, matches_before);
  EXPECT_EQ(in_reference_1, observed.matches[1].size() - 1);
  EXPECT_LT(center_distance(refined.cam_from_world, truth), 0.05);

  // Without four points the matches alone would let the position slide: the pose is kept.
  observed.points.resize(3);
  const JointRefinement kept =
      refine_on_points_and_matches(scene.camera, truth, observed.points, observed.matches, posed(scene), {});
  EXPECT_TRUE(kept.points.empty() && kept.matches.empty());
  EXPECT_EQ(kept.cam_from_world.translation, truth.translation);
}

}  // namespace
}  // namespace obscura
