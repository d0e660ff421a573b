#include "obscura/estimators/absolute_pose.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "obscura/estimators/synthetic_scene_test_util.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

using testing::make_scene;
using testing::project_in_image;
using testing::random_pixel;

struct Correspondences {
  std::vector<Eigen::Vector2d> points2D;
  std::vector<Eigen::Vector3d> points3D;
  std::vector<char> is_inlier;
};

Correspondences make_correspondences(Random& random, const testing::SyntheticScene& scene, double noise, double outliers) {
  Correspondences c;
  for (const Eigen::Vector3d& X : scene.points) {
    Eigen::Vector2d pixel;
    if (!project_in_image(scene.camera, scene.query_from_world, X, &pixel)) continue;
    const bool outlier = random.uniform() < outliers;
    c.points2D.push_back(outlier ? random_pixel(random, scene.camera)
                                 : Eigen::Vector2d(pixel + noise * Eigen::Vector2d(random.normal(), random.normal())));
    c.points3D.push_back(X);
    c.is_inlier.push_back(!outlier);
  }
  return c;
}

void expect_pose_near(const PoseEstimate& estimate, const PoseMatrix& truth, double max_position, double max_angle_deg) {
  ASSERT_TRUE(estimate.success) << estimate.failure_reason;
  EXPECT_LT(center_distance(estimate.cam_from_world, truth.to_rigid()), max_position);
  EXPECT_LT(rotation_distance_deg(estimate.cam_from_world, truth.to_rigid()), max_angle_deg);
}

TEST(AbsolutePose, ExactDataGivesThePoseWithin1mmAnd001Degrees) {
  Random random(1);
  for (int trial = 0; trial < 10; ++trial) {
    const testing::SyntheticScene scene = make_scene(random, 1, 300);
    const Correspondences c = make_correspondences(random, scene, 0, 0);
    ASSERT_GE(c.points2D.size(), 50u);
    const PoseEstimate estimate = estimate_absolute_pose(scene.camera, c.points2D, c.points3D, {});
    expect_pose_near(estimate, scene.query_from_world, 1e-3, 0.01);
    EXPECT_EQ(estimate.num_inliers, static_cast<int>(c.points2D.size()));
  }
}

TEST(AbsolutePose, NoiseAndSeventyPercentOutliersStayWithin5cmAnd05Degrees) {
  Random random(2);
  for (const double outliers : {0.0, 0.3, 0.5, 0.7}) {
    for (int trial = 0; trial < 5; ++trial) {
      const testing::SyntheticScene scene = make_scene(random, 1, 600);
      const Correspondences c = make_correspondences(random, scene, 1.0, outliers);
      AbsolutePoseOptions options;
      options.ransac.seed = trial;
      const PoseEstimate estimate = estimate_absolute_pose(scene.camera, c.points2D, c.points3D, options);
      expect_pose_near(estimate, scene.query_from_world, 0.05, 0.5);
      // The inlier mask finds the true inliers (a few random outliers land within 8 px).
      int recovered = 0, true_inliers = 0;
      for (size_t i = 0; i < c.is_inlier.size(); ++i) {
        true_inliers += c.is_inlier[i];
        recovered += c.is_inlier[i] && estimate.inliers[0][i];
      }
      EXPECT_GE(recovered, 0.95 * true_inliers) << "outliers " << outliers;
    }
  }
}

// Where few correspondences are right, two-point samples for the translation are all
// correct far more often than P3P's three (here 1 in 100 against 1 in 1,000): with the
// same 600 samples, P3P finds the pose about half the time, a known rotation nearly
// always. The refinement still moves the rotation, which was given 0.2 deg off.
TEST(AbsolutePose, AKnownRotationFindsThePoseAtNinetyPercentOutliersWhereP3POftenDoesNot) {
  Random random(5);
  int p3p_found = 0, known_rotation_found = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const testing::SyntheticScene scene = make_scene(random, 1, 800);
    const Correspondences c = make_correspondences(random, scene, 1.0, 0.9);
    AbsolutePoseOptions options;
    options.ransac.seed = trial;
    options.ransac.max_iterations = 600;
    const auto found = [&](const PoseEstimate& estimate) {
      return estimate.success && center_distance(estimate.cam_from_world, scene.query_from_world.to_rigid()) < 0.1 &&
             rotation_distance_deg(estimate.cam_from_world, scene.query_from_world.to_rigid()) < 0.5;
    };
    p3p_found += found(estimate_absolute_pose(scene.camera, c.points2D, c.points3D, options));
    const Eigen::Matrix3d off =
        Eigen::AngleAxisd(0.2 * M_PI / 180, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
    options.known_rotation = off * scene.query_from_world.R;
    const PoseEstimate estimate = estimate_absolute_pose(scene.camera, c.points2D, c.points3D, options);
    known_rotation_found += found(estimate);
    EXPECT_GT(rotation_distance_deg(estimate.cam_from_world, Rigid3d(*options.known_rotation, Eigen::Vector3d::Zero())),
              1e-4);
  }
  EXPECT_EQ(known_rotation_found, 6);
  EXPECT_LT(p3p_found, known_rotation_found);
  AbsolutePoseOptions bad;
  bad.known_rotation = 2.0 * Eigen::Matrix3d::Identity();
  Random unused(6);
  const testing::SyntheticScene scene = make_scene(unused, 1, 50);
  const Correspondences c = make_correspondences(unused, scene, 0, 0);
  try {
    estimate_absolute_pose(scene.camera, c.points2D, c.points3D, bad);
    ADD_FAILURE() << "a scaled identity was taken for a rotation";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("known_rotation"), std::string::npos) << error.what();
  }
}

TEST(AbsolutePose, SameSeedSameResultAndProsacIsUsedWithScores) {
  Random random(3);
  const testing::SyntheticScene scene = make_scene(random, 1, 400);
  const Correspondences c = make_correspondences(random, scene, 1.0, 0.5);
  AbsolutePoseOptions options;
  options.ransac.seed = 42;
  const PoseEstimate a = estimate_absolute_pose(scene.camera, c.points2D, c.points3D, options);
  const PoseEstimate b = estimate_absolute_pose(scene.camera, c.points2D, c.points3D, options);
  ASSERT_TRUE(a.success);
  EXPECT_EQ(a.cam_from_world.translation, b.cam_from_world.translation);
  EXPECT_EQ(a.statistics.iterations, b.statistics.iterations);
  EXPECT_FALSE(a.statistics.used_prosac);
  // Scores that rank the true inliers first: PROSAC finds the pose in far fewer samples.
  std::vector<float> scores;
  for (char inlier : c.is_inlier) scores.push_back(inlier ? 1.0f : 0.0f);
  const PoseEstimate prosac = estimate_absolute_pose(scene.camera, c.points2D, c.points3D, options, scores);
  expect_pose_near(prosac, scene.query_from_world, 0.05, 0.5);
  EXPECT_TRUE(prosac.statistics.used_prosac);
  EXPECT_LE(prosac.statistics.iterations, a.statistics.iterations);
}

TEST(AbsolutePose, DegenerateInputFailsWithAReason) {
  Random random(4);
  const testing::SyntheticScene scene = make_scene(random, 1, 100);
  Correspondences c = make_correspondences(random, scene, 0, 0);
  const AbsolutePoseOptions options;
  std::vector<Eigen::Vector2d> two(c.points2D.begin(), c.points2D.begin() + 2);
  std::vector<Eigen::Vector3d> two3(c.points3D.begin(), c.points3D.begin() + 2);
  PoseEstimate estimate = estimate_absolute_pose(scene.camera, two, two3, options);
  EXPECT_FALSE(estimate.success);
  EXPECT_NE(estimate.failure_reason.find("too few matches"), std::string::npos) << estimate.failure_reason;

  Correspondences nan = c;
  nan.points2D[5].x() = std::nan("");
  estimate = estimate_absolute_pose(scene.camera, nan.points2D, nan.points3D, options);
  EXPECT_FALSE(estimate.success);
  EXPECT_NE(estimate.failure_reason.find("non-finite"), std::string::npos) << estimate.failure_reason;

  Correspondences line = c;
  for (size_t i = 0; i < line.points3D.size(); ++i) line.points3D[i] = Eigen::Vector3d(0.1 * i, 0.05 * i, 0.02 * i);
  estimate = estimate_absolute_pose(scene.camera, line.points2D, line.points3D, options);
  EXPECT_FALSE(estimate.success);
  EXPECT_NE(estimate.failure_reason.find("collinear"), std::string::npos) << estimate.failure_reason;

  // Pure noise: terminates (max_iterations) and reports failure.
  Correspondences junk = c;
  for (auto& p : junk.points2D) p = random_pixel(random, scene.camera);
  AbsolutePoseOptions strict = options;
  strict.min_inliers = 30;
  strict.ransac.max_iterations = 2000;
  estimate = estimate_absolute_pose(scene.camera, junk.points2D, junk.points3D, strict);
  EXPECT_FALSE(estimate.success);
  EXPECT_FALSE(estimate.failure_reason.empty());

  EXPECT_THROW(estimate_absolute_pose(scene.camera, c.points2D, two3, options), Error);
  AbsolutePoseOptions bad = options;
  bad.ransac.confidence = 1.5;
  EXPECT_THROW(estimate_absolute_pose(scene.camera, c.points2D, c.points3D, bad), Error);
}

}  // namespace
}  // namespace obscura
