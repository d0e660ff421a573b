#include "obscura/localization/track_check.h"

#include <gtest/gtest.h>

namespace obscura {
namespace {

Camera pinhole() {
  Camera camera;
  camera.model = CameraModel::kPinhole;
  camera.width = 640;
  camera.height = 480;
  camera.params = {500, 500, 320, 240};
  return camera;
}

QueryPoint3D point_at(const Camera& camera, const Eigen::Vector3d& world, int references, double pixel_offset) {
  QueryPoint3D point;
  point.point = world;
  point.query_point = camera.project(world) + Eigen::Vector2d(pixel_offset, 0);
  for (int r = 0; r < references; ++r) {
    point.references.push_back(r);
    point.reference_points.emplace_back(0, 0);
  }
  return point;
}

TEST(TrackCheck, CountsThePointsThePoseReprojectsWithinTheThreshold) {
  const Camera camera = pinhole();
  std::vector<QueryPoint3D> points;
  for (int i = 0; i < 6; ++i) points.push_back(point_at(camera, {0.1 * i - 0.3, 0.05 * i, 4.0}, 3, 0.5));
  for (int i = 0; i < 4; ++i) points.push_back(point_at(camera, {0.1 * i, -0.2, 5.0}, 3, 9.0));
  const TrackAgreement agreement = track_agreement(camera, Rigid3d(), points, 4.0);
  EXPECT_EQ(agreement.points, 10);
  EXPECT_EQ(agreement.agreeing, 6);
  EXPECT_DOUBLE_EQ(agreement.share(), 0.6);
  // Without an angle, every point is checked.
  EXPECT_EQ(agreement.constraining_points, 10);
  EXPECT_EQ(agreement.constraining_agreeing, 6);

  // A pose 1 m to the side reprojects none of them.
  Rigid3d shifted;
  shifted.translation = Eigen::Vector3d(1.0, 0, 0);
  EXPECT_EQ(track_agreement(camera, shifted, points, 4.0).agreeing, 0);
  // Points behind the camera never agree.
  Rigid3d turned;
  turned.translation = Eigen::Vector3d(0, 0, -10.0);
  EXPECT_EQ(track_agreement(camera, turned, points, 1e6).agreeing, 0);
}

TEST(TrackCheck, EpipolarPlaneSpreadIsTheWidestAngleBetweenThePlanesThroughTheRay) {
  const Eigen::Vector3d center(0, 0, 0);
  const Eigen::Vector3d ray(0, 0, 1);
  EXPECT_NEAR(epipolar_plane_spread_deg(center, ray, {{1, 0, 0}, {2, 0, 3}, {-1, 0, 9}}), 0.0, 1e-9);
  EXPECT_NEAR(epipolar_plane_spread_deg(center, ray, {{1, 0, 0}, {0, 1, 0}}), 90.0, 1e-9);
  EXPECT_NEAR(epipolar_plane_spread_deg(center, ray, {{1, 0, 0}, {1, 1, 4}, {2, 0, 0}}), 45.0, 1e-9);
  // Planes are lines through the ray: a centre on the opposite side spans no angle.
  EXPECT_NEAR(epipolar_plane_spread_deg(center, ray, {{1, 1, 0}, {-1, -1, 0}}), 0.0, 1e-9);
  // A centre on the ray lies in every plane and widens nothing.
  EXPECT_NEAR(epipolar_plane_spread_deg(center, ray, {{1, 0, 0}, {0, 0, 5}, {0, 1, 1}}), 90.0, 1e-9);
  EXPECT_NEAR(epipolar_plane_spread_deg({0, 0, 1}, ray, {{1, 0, 0}, {2, 0, 5}}), 0.0, 1e-9);
}

TEST(TrackCheck, PointsWhoseReferencesShareOneEpipolarPlaneWithTheQueryRayAreNotCounted) {
  const Camera camera = pinhole();
  std::vector<PosedReference> references;
  for (const Eigen::Vector3d& center : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(-1, 1, 0)}) {
    references.push_back({&camera, Rigid3d::from_center(Eigen::Matrix3d::Identity(), center)});
  }
  std::vector<QueryPoint3D> points;
  // Six points seen from references around the query, which agree with the pose...
  for (int i = 0; i < 6; ++i) {
    QueryPoint3D point = point_at(camera, {0.1 * i - 0.3, 0.05 * i, 4.0}, 3, 0.5);
    point.references = {0, 1, 2};
    points.push_back(point);
  }
  // ...and four 30 px off, whose references lie in one plane with the query ray: scene
  // points of that plane that matching along the ray's epipolar lines picked up.
  for (int i = 0; i < 4; ++i) {
    QueryPoint3D point = point_at(camera, {0.1 * i, -0.2, 5.0}, 3, 30.0);
    const Eigen::Vector3d ray = camera.unproject(point.query_point).value();
    const Eigen::Vector3d along = ray.cross(Eigen::Vector3d::UnitY()).normalized();
    point.references.clear();
    for (const Eigen::Vector3d& center : {Eigen::Vector3d(0.5 * along + 2 * ray), Eigen::Vector3d(1.0 * along),
                                          Eigen::Vector3d(1.5 * along - ray)}) {
      point.references.push_back(static_cast<int>(references.size()));
      references.push_back({&camera, Rigid3d::from_center(Eigen::Matrix3d::Identity(), center)});
    }
    points.push_back(point);
  }
  const TrackAgreement agreement = track_agreement(camera, Rigid3d(), points, 4.0, references, 2.0);
  EXPECT_EQ(agreement.points, 10);
  EXPECT_EQ(agreement.agreeing, 6);
  EXPECT_EQ(agreement.constraining_points, 6);
  EXPECT_EQ(agreement.constraining_agreeing, 6);
  TrackCheckOptions check;
  check.min_tracks = 6;
  check.min_agreement = 0.7;
  EXPECT_TRUE(passes_track_check(agreement, check));
  EXPECT_FALSE(passes_track_check(track_agreement(camera, Rigid3d(), points, 4.0), check));
}

TEST(TrackCheck, NeedsEnoughPointsAndEnoughOfThemAgreeing) {
  TrackCheckOptions check;
  check.min_tracks = 10;
  check.min_agreement = 0.5;
  EXPECT_TRUE(passes_track_check({10, 5, 10, 5}, check));
  EXPECT_FALSE(passes_track_check({10, 4, 10, 4}, check));
  EXPECT_FALSE(passes_track_check({9, 9, 9, 9}, check));
  EXPECT_FALSE(passes_track_check({}, check));
  // Only the constraining points are checked.
  EXPECT_TRUE(passes_track_check({30, 5, 10, 5}, check));
  EXPECT_FALSE(passes_track_check({30, 30, 9, 9}, check));
  EXPECT_EQ(TrackAgreement{}.share(), 0.0);
}

TEST(TrackCheck, KeepsOnlyPointsThreeReferencesAgreeOn) {
  const Camera camera = pinhole();
  std::vector<QueryPoint3D> points;
  for (int references : {2, 3, 4, 2, 5}) points.push_back(point_at(camera, {0, 0, 3.0 + references}, references, 0));
  const std::vector<QueryPoint3D> kept = points_seen_by_three_references(points);
  ASSERT_EQ(kept.size(), 3u);
  for (const QueryPoint3D& point : kept) EXPECT_GE(point.references.size(), 3u);
  EXPECT_DOUBLE_EQ(kept[0].point.z(), 6.0);
}

}  // namespace
}  // namespace obscura
