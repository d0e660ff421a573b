#include "obscura/localization/pose_uncertainty.h"

#include <cmath>
#include <functional>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "obscura/geometry/synthetic.h"
#include "obscura/geometry/triangulation.h"
#include "obscura/localization/lt_localization.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

Camera pinhole() { return Camera(CameraModel::kPinhole, 1000, 800, {800, 800, 500, 400}); }

// A query at the origin looking down +z, references at `reference_centers` looking down
// +z too, and scene points drawn by `draw_point` until `num_points` that all of them see.
struct Scene {
  Camera camera = pinhole();
  Rigid3d query;
  std::vector<Rigid3d> reference_poses;
  std::vector<Eigen::Vector3d> points;

  Scene(const std::vector<Eigen::Vector3d>& reference_centers, const std::function<Eigen::Vector3d(Random&)>& draw_point,
        int num_points, Random& random) {
    for (const Eigen::Vector3d& center : reference_centers) {
      const PoseMatrix pose = look_at(center, center + Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0));
      reference_poses.emplace_back(pose.R, pose.t);
    }
    while (static_cast<int>(points.size()) < num_points) {
      const Eigen::Vector3d point = draw_point(random);
      bool seen = true;
      for (const Rigid3d& pose : reference_poses) {
        const Eigen::Vector2d pixel = camera.project(pose * point);
        seen = seen && (pose * point).z() > 0 && pixel.x() > 0 && pixel.x() < camera.width && pixel.y() > 0 &&
               pixel.y() < camera.height;
      }
      if (seen) points.push_back(point);
    }
  }

  std::vector<PosedReference> posed() const {
    std::vector<PosedReference> posed;
    for (const Rigid3d& pose : reference_poses) posed.push_back({&camera, pose});
    return posed;
  }

  Eigen::Vector2d noisy(const Rigid3d& pose, const Eigen::Vector3d& point, double sigma, Random& random) const {
    return camera.project(pose * point) + sigma * Eigen::Vector2d(random.normal(), random.normal());
  }

  // Every point observed with `sigma` pixels of noise and triangulated from the references.
  std::vector<QueryPoint3D> observe(double sigma, Random& random) const {
    std::vector<QueryPoint3D> observed;
    for (const Eigen::Vector3d& point : points) {
      QueryPoint3D query_point;
      query_point.query_point = noisy(query, point, sigma, random);
      std::vector<TriangulationView> views;
      for (size_t r = 0; r < reference_poses.size(); ++r) {
        query_point.references.push_back(static_cast<int>(r));
        query_point.reference_points.push_back(noisy(reference_poses[r], point, sigma, random));
        views.push_back({reference_poses[r], &camera, query_point.reference_points.back()});
      }
      const TriangulatedPoint triangulated = triangulate_point(views, {});
      if (!triangulated.success()) continue;
      query_point.point = triangulated.point;
      observed.push_back(query_point);
    }
    return observed;
  }
};

// The pose as LT and E5+1's track refinement estimate it: P3P LO-RANSAC on the points.
Rigid3d estimate(const Camera& camera, const std::vector<QueryPoint3D>& points, uint64_t seed) {
  LocalizeOptions options;
  options.ransac.seed = seed;
  const PoseEstimate estimate = estimate_pose_from_points(camera, points, options, options.min_inliers);
  EXPECT_TRUE(estimate.success) << estimate.failure_reason;
  return estimate.cam_from_world;
}

// A facade surveyed from beside the query: references to either side, points 4-12 m away.
const std::vector<Eigen::Vector3d> kBeside = {{-1.0, 0, 0}, {1.0, 0, 0}, {-0.5, 0.3, -0.8}, {0.5, -0.3, -0.8}};
Eigen::Vector3d facade_point(Random& random) {
  const double depth = random.uniform(4.0, 12.0);
  return {random.uniform(-0.4, 0.4) * depth, random.uniform(-0.3, 0.3) * depth, depth};
}
// A street: references ahead of and behind the query on its path, points on the two
// house fronts 6 m to either side, 8-40 m ahead.
const std::vector<Eigen::Vector3d> kAlongThePath = {{0.1, 0, -2.0}, {-0.1, 0, -1.0}, {0.1, 0, 1.0}, {0, 0.1, 2.0}};
Eigen::Vector3d house_front_point(Random& random) {
  return {random.uniform() < 0.5 ? -6.0 : 6.0, random.uniform(-3.0, 2.0), random.uniform(8.0, 40.0)};
}

// Poses estimated from many noisy observations of `scene`, against the uncertainty each
// one predicts for itself.
struct MonteCarlo {
  Eigen::Matrix3d predicted = Eigen::Matrix3d::Zero();  // mean predicted centre covariance
  Eigen::Matrix3d observed = Eigen::Matrix3d::Zero();   // second moment of the centre errors
  double mean_pixel_sigma = 0;
  double mean_mahalanobis2 = 0;

  MonteCarlo(const Scene& scene, double sigma, int trials, Random& random) {
    for (int trial = 0; trial < trials; ++trial) {
      const std::vector<QueryPoint3D> points = scene.observe(sigma, random);
      const Rigid3d pose = estimate(scene.camera, points, trial);
      const std::optional<PoseUncertainty> uncertainty =
          pose_uncertainty(scene.camera, pose, points, scene.posed(), 4.0);
      if (!uncertainty) {
        ADD_FAILURE() << "no uncertainty at trial " << trial;
        return;
      }
      EXPECT_EQ(uncertainty->num_points, static_cast<int>(points.size()));
      const Eigen::Vector3d offset = pose.center() - scene.query.center();
      predicted += uncertainty->covariance.bottomRightCorner<3, 3>() / trials;
      observed += offset * offset.transpose() / trials;
      mean_pixel_sigma += uncertainty->pixel_sigma / trials;
      mean_mahalanobis2 += uncertainty->squared_position_mahalanobis(offset) / trials;
    }
  }

  Eigen::Vector3d predicted_weakest() const {
    return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(predicted).eigenvectors().col(2);
  }
  // Observed over predicted standard deviation along a direction.
  double ratio_along(const Eigen::Vector3d& direction) const {
    return std::sqrt(direction.dot(observed * direction) / direction.dot(predicted * direction));
  }
};

TEST(PoseUncertainty, PredictsTheSpreadOfPosesEstimatedFromNoisyPoints) {
  Random random(7);
  const double sigma = 0.7;
  const MonteCarlo result(Scene(kBeside, facade_point, 60, random), sigma, 300, random);
  // The noise level is found from the residuals.
  EXPECT_NEAR(result.mean_pixel_sigma, sigma, 0.1 * sigma);
  // Calibrated: a χ² with three degrees of freedom has mean 3 (the mean of 300 has a
  // standard deviation of 0.14).
  EXPECT_NEAR(result.mean_mahalanobis2, 3.0, 0.6);
  EXPECT_NEAR(result.ratio_along(result.predicted_weakest()), 1.0, 0.2);
}

TEST(PoseUncertainty, FollowsTheShapeOfTheSpreadAlongAStreet) {
  Random random(3);
  const MonteCarlo result(Scene(kAlongThePath, house_front_point, 60, random), 0.5, 300, random);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> predicted(result.predicted);
  EXPECT_NEAR(result.mean_mahalanobis2, 3.0, 0.6);
  // The poses spread as much as predicted in each principal direction.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(result.ratio_along(predicted.eigenvectors().col(k)), 1.0, 0.2) << k;
}

TEST(PoseUncertainty, RestsOnlyOnThePointsThePoseReprojects) {
  Random random(11);
  const Scene scene(kBeside, facade_point, 40, random);
  std::vector<QueryPoint3D> points = scene.observe(0.5, random);
  const std::optional<PoseUncertainty> all = pose_uncertainty(scene.camera, scene.query, points, scene.posed(), 4.0);
  ASSERT_TRUE(all);
  // Ten points moved 20 px in the query: outliers of this pose, not counted.
  for (int i = 0; i < 10; ++i) points[i].query_point.x() += 20;
  const std::optional<PoseUncertainty> without =
      pose_uncertainty(scene.camera, scene.query, points, scene.posed(), 4.0);
  ASSERT_TRUE(without);
  EXPECT_EQ(all->num_points, static_cast<int>(points.size()));
  EXPECT_EQ(without->num_points, all->num_points - 10);
  EXPECT_NEAR(without->pixel_sigma, all->pixel_sigma, 0.2 * all->pixel_sigma);
  EXPECT_GT(without->position_sigma(), all->position_sigma());

  // Three points cannot determine six degrees of freedom with redundancy to spare.
  points.resize(13);
  EXPECT_FALSE(pose_uncertainty(scene.camera, scene.query, points, scene.posed(), 4.0));
  // A point seen by one reference only has no triangulation of its own.
  std::vector<QueryPoint3D> single = scene.observe(0.5, random);
  for (QueryPoint3D& point : single) {
    point.references.resize(1);
    point.reference_points.resize(1);
  }
  EXPECT_FALSE(pose_uncertainty(scene.camera, scene.query, single, scene.posed(), 4.0));
}

}  // namespace
}  // namespace obscura
