#include "obscura/estimators/relative_pose.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "obscura/estimators/synthetic_scene_test_util.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

using testing::make_scene;
using testing::project_in_image;
using testing::random_pixel;

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / std::numbers::pi;
}

// Matches between the scene's query (image 1) and its first reference (image 2), with
// the true triangulation angle of each; a fraction `outliers` is replaced by random
// pixel pairs (angle -1).
struct TwoViewMatches {
  std::vector<Eigen::Vector2d> points1, points2;
  std::vector<double> true_parallax_deg;
};

TwoViewMatches make_matches(Random& random, const testing::SyntheticScene& scene, double noise, double outliers) {
  TwoViewMatches matches;
  const PoseMatrix& cam1 = scene.query_from_world;
  const PoseMatrix& cam2 = scene.references[0];
  for (const Eigen::Vector3d& X : scene.points) {
    Eigen::Vector2d p1, p2;
    if (!project_in_image(scene.camera, cam1, X, &p1) || !project_in_image(scene.camera, cam2, X, &p2)) continue;
    double parallax = angle_deg(X - cam1.center(), X - cam2.center());
    if (random.uniform() < outliers) {
      p1 = random_pixel(random, scene.camera);
      p2 = random_pixel(random, scene.camera);
      parallax = -1;
    } else {
      p1 += noise * Eigen::Vector2d(random.normal(), random.normal());
      p2 += noise * Eigen::Vector2d(random.normal(), random.normal());
    }
    matches.points1.push_back(p1);
    matches.points2.push_back(p2);
    matches.true_parallax_deg.push_back(parallax);
  }
  return matches;
}

// Relative pose with a unit translation, as two views determine it.
PoseMatrix true_relative_pose(const testing::SyntheticScene& scene) {
  PoseMatrix relative = scene.references[0] * scene.query_from_world.inverse();
  relative.t.normalize();
  return relative;
}

TEST(RelativePose, ExactMatchesGiveThePoseAndTheTriangulationAngles) {
  Random random(1);
  for (int trial = 0; trial < 5; ++trial) {
    const testing::SyntheticScene scene = make_scene(random, 1, 600);
    const TwoViewMatches matches = make_matches(random, scene, 0, 0);
    ASSERT_GE(matches.points1.size(), 50u);
    const RelativePoseEstimate estimate =
        estimate_relative_pose(scene.camera, matches.points1, scene.camera, matches.points2, {});
    ASSERT_TRUE(estimate.success) << estimate.failure_reason;
    const PoseMatrix truth = true_relative_pose(scene);
    EXPECT_LT(rotation_distance_deg(estimate.cam2_from_cam1, truth.to_rigid()), 0.01);
    EXPECT_LT(angle_deg(estimate.cam2_from_cam1.translation, truth.t), 0.01);
    EXPECT_EQ(estimate.num_inliers, static_cast<int>(matches.points1.size()));
    ASSERT_EQ(estimate.inlier_parallax_deg.size(), matches.points1.size());
    for (size_t i = 0; i < matches.points1.size(); ++i) {
      EXPECT_NEAR(estimate.inlier_parallax_deg[i], matches.true_parallax_deg[i], 1e-3);
    }
  }
}

// With 0.5 px noise (a quarter of the 2 px threshold) and up to 60 % outliers: the
// inliers are the true matches (allowing
// the few outliers that happen to lie near their epipolar line), the pose is within 1°
// and the baseline direction within 3° (10° for baselines under 2 m, a fifth of the
// depth, where it is weakly determined).
TEST(RelativePose, NoiseAndOutliersKeepTheTrueMatches) {
  Random random(2);
  for (const double outliers : {0.0, 0.3, 0.6}) {
    for (int trial = 0; trial < 3; ++trial) {
      const testing::SyntheticScene scene = make_scene(random, 1, 800);
      const TwoViewMatches matches = make_matches(random, scene, 0.5, outliers);
      RelativePoseOptions options;
      options.ransac.seed = trial;
      const RelativePoseEstimate estimate =
          estimate_relative_pose(scene.camera, matches.points1, scene.camera, matches.points2, options);
      ASSERT_TRUE(estimate.success) << estimate.failure_reason;
      const PoseMatrix truth = true_relative_pose(scene);
      EXPECT_LT(rotation_distance_deg(estimate.cam2_from_cam1, truth.to_rigid()), 1.0);
      const double baseline = (scene.references[0].center() - scene.query_from_world.center()).norm();
      EXPECT_LT(angle_deg(estimate.cam2_from_cam1.translation, truth.t), baseline >= 2 ? 3.0 : 10.0)
          << "baseline " << baseline << " m";
      int true_matches = 0, kept_true = 0, kept_false = 0;
      for (size_t i = 0; i < matches.points1.size(); ++i) {
        const bool is_true = matches.true_parallax_deg[i] >= 0;
        true_matches += is_true;
        kept_true += is_true && estimate.inliers[i];
        kept_false += !is_true && estimate.inliers[i];
      }
      EXPECT_GE(kept_true, 0.9 * true_matches);
      EXPECT_LE(kept_false, 0.05 * matches.points1.size() + 2);
    }
  }
}

TEST(RelativePose, RandomMatchesAreNotVerified) {
  Random random(3);
  const Camera camera{CameraModel::kPinhole, 1000, 800, {800, 800, 500, 400}};
  std::vector<Eigen::Vector2d> points1, points2;
  for (int i = 0; i < 200; ++i) {
    points1.push_back(random_pixel(random, camera));
    points2.push_back(random_pixel(random, camera));
  }
  RelativePoseOptions options;
  options.min_inliers = 30;
  const RelativePoseEstimate estimate = estimate_relative_pose(camera, points1, camera, points2, options);
  EXPECT_FALSE(estimate.success);
  EXPECT_LT(estimate.num_inliers, 30);
}

TEST(RelativePose, BadInputIsAnErrorOrAFailureWithAReason) {
  const Camera camera{CameraModel::kPinhole, 1000, 800, {800, 800, 500, 400}};
  const std::vector<Eigen::Vector2d> four(4, Eigen::Vector2d(10, 10));
  const std::vector<Eigen::Vector2d> three(3, Eigen::Vector2d(10, 10));
  EXPECT_THROW(estimate_relative_pose(camera, four, camera, three, {}), Error);
  EXPECT_THROW(estimate_relative_pose(camera, four, camera, four, {}, {1.0f}), Error);
  RelativePoseOptions options;
  options.min_inliers = 4;
  EXPECT_THROW(estimate_relative_pose(camera, four, camera, four, options), Error);
  const RelativePoseEstimate too_few = estimate_relative_pose(camera, four, camera, four, {});
  EXPECT_FALSE(too_few.success);
  EXPECT_NE(too_few.failure_reason.find("too few matches"), std::string::npos);
  std::vector<Eigen::Vector2d> with_nan(10, Eigen::Vector2d(10, 10));
  with_nan[3].x() = std::nan("");
  const RelativePoseEstimate invalid = estimate_relative_pose(camera, with_nan, camera, with_nan, {});
  EXPECT_FALSE(invalid.success);
  EXPECT_NE(invalid.failure_reason.find("non-finite"), std::string::npos);
}

}  // namespace
}  // namespace obscura
