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
  const TrackAgreement agreement = track_agreement(camera, Rigid3d(), points, {}, {});
  EXPECT_EQ(agreement.points, 10);
  EXPECT_EQ(agreement.agreeing, 6);
  EXPECT_DOUBLE_EQ(agreement.share(), 0.6);
  // Without an angle, every point is checked.
  EXPECT_EQ(agreement.constraining_points, 10);
  EXPECT_EQ(agreement.constraining_agreeing, 6);

  // A pose 1 m to the side reprojects none of them.
  Rigid3d shifted;
  shifted.translation = Eigen::Vector3d(1.0, 0, 0);
  EXPECT_EQ(track_agreement(camera, shifted, points, {}, {}).agreeing, 0);
  // Points behind the camera never agree.
  Rigid3d turned;
  turned.translation = Eigen::Vector3d(0, 0, -10.0);
  EXPECT_EQ(track_agreement(camera, turned, points, {}, {1e6}).agreeing, 0);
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
  const TrackAgreement agreement = track_agreement(camera, Rigid3d(), points, references, {4.0, 2.0});
  EXPECT_EQ(agreement.points, 10);
  EXPECT_EQ(agreement.agreeing, 6);
  EXPECT_EQ(agreement.constraining_points, 6);
  EXPECT_EQ(agreement.constraining_agreeing, 6);
  TrackCheckOptions check;
  check.min_tracks = 6;
  check.min_agreement = 0.7;
  EXPECT_TRUE(passes_track_check(agreement, check));
  EXPECT_FALSE(passes_track_check(track_agreement(camera, Rigid3d(), points, references, {4.0, 0.0}), check));
}

// A street: the query looks along the path of the references (z), with facade points
// near it on both sides and points far down the street.
struct Street {
  Camera camera = pinhole();
  std::vector<PosedReference> references;
  std::vector<QueryPoint3D> near_points, far_points;
  Street() {
    for (const double z : {-1.0, 1.0, 2.0}) {
      references.push_back({&camera, Rigid3d::from_center(Eigen::Matrix3d::Identity(), {0, 0, z})});
    }
    for (int i = 0; i < 12; ++i) {
      const double side = i % 2 == 0 ? -1.0 : 1.0;
      near_points.push_back(point_at(camera, {side * 0.8, 0.1 * i - 0.6, 2.0 + 0.2 * i}, 3, 0.5));
      far_points.push_back(point_at(camera, {0.2 * i - 1.2, 0.1 * i - 0.5, 200.0}, 3, 0.5));
    }
  }
};

TEST(TrackCheck, PointsThatBarelyMoveOverAStepOfTheMapCannotPlaceThePose) {
  const Street street;
  TrackAgreementOptions options;
  options.position_test = true;
  std::vector<QueryPoint3D> points = street.far_points;
  points.insert(points.end(), street.near_points.begin(), street.near_points.end());
  // At the true pose the two nearest references are 2 apart: over that step the near
  // points move tens of pixels, the far ones less than one.
  const TrackAgreement agreement = track_agreement(street.camera, Rigid3d(), points, street.references, options);
  EXPECT_EQ(agreement.agreeing, 24);
  EXPECT_EQ(agreement.constraining_agreeing, 24);
  EXPECT_EQ(agreement.placing_agreeing, 12);
  EXPECT_DOUBLE_EQ(agreement.map_step, 2.0);
  TrackCheckOptions check;
  check.min_tracks = 10;
  EXPECT_TRUE(passes_track_check(agreement, check));

  // A pose slid 0.8 down the street agrees with every far point and no near one. Without
  // the test it passes (12 of 24 agree); with it, the far points do not place it.
  const Rigid3d slid = Rigid3d::from_center(Eigen::Matrix3d::Identity(), {0, 0, 0.8});
  const TrackAgreement without = track_agreement(street.camera, slid, points, street.references, {});
  EXPECT_EQ(without.agreeing, 12);
  EXPECT_FALSE(without.placing_agreeing.has_value());
  EXPECT_TRUE(passes_track_check(without, check));
  const TrackAgreement with = track_agreement(street.camera, slid, points, street.references, options);
  EXPECT_EQ(with.constraining_agreeing, 12);
  EXPECT_EQ(with.placing_agreeing, 0);
  EXPECT_DOUBLE_EQ(with.map_step, 1.0);  // from the reference at 1 to the one at 2
  EXPECT_FALSE(passes_track_check(with, check));

  // With the far points alone, no pose can be placed, the true one included.
  const TrackAgreement far_only =
      track_agreement(street.camera, Rigid3d(), street.far_points, street.references, options);
  EXPECT_EQ(far_only.constraining_agreeing, 12);
  EXPECT_EQ(far_only.placing_agreeing, 0);
  EXPECT_FALSE(passes_track_check(far_only, check));

  // A query standing where a reference stands is placed as well: the step is the map's.
  const Rigid3d at_reference = Rigid3d::from_center(Eigen::Matrix3d::Identity(), {0, 0, 1});
  std::vector<QueryPoint3D> seen_from_there;
  for (QueryPoint3D point : street.near_points) {
    point.query_point = street.camera.project(at_reference * point.point);
    seen_from_there.push_back(point);
  }
  const TrackAgreement there =
      track_agreement(street.camera, at_reference, seen_from_there, street.references, options);
  EXPECT_EQ(there.placing_agreeing, 12);
  EXPECT_DOUBLE_EQ(there.map_step, 1.0);
  // Without two distinct reference centres there is no step, and no test.
  EXPECT_FALSE(track_agreement(street.camera, Rigid3d(), points, {street.references[0]}, options)
                   .placing_agreeing.has_value());
}

TrackAgreement counted(int points, int agreeing, int constraining, int constraining_agreeing,
                       std::optional<int> placing = std::nullopt) {
  TrackAgreement agreement;
  agreement.points = points;
  agreement.agreeing = agreeing;
  agreement.constraining_points = constraining;
  agreement.constraining_agreeing = constraining_agreeing;
  agreement.placing_agreeing = placing;
  return agreement;
}

TEST(TrackCheck, NeedsEnoughPointsAndEnoughOfThemAgreeing) {
  TrackCheckOptions check;
  check.min_tracks = 10;
  check.min_agreement = 0.5;
  EXPECT_TRUE(passes_track_check(counted(10, 5, 10, 5), check));
  EXPECT_FALSE(passes_track_check(counted(10, 4, 10, 4), check));
  EXPECT_FALSE(passes_track_check(counted(9, 9, 9, 9), check));
  EXPECT_FALSE(passes_track_check(TrackAgreement{}, check));
  // Only the constraining points are checked.
  EXPECT_TRUE(passes_track_check(counted(30, 5, 10, 5), check));
  EXPECT_FALSE(passes_track_check(counted(30, 30, 9, 9), check));
  // With the position test, min_tracks of the agreeing points must place the pose.
  EXPECT_TRUE(passes_track_check(counted(40, 20, 40, 20, 10), check));
  EXPECT_FALSE(passes_track_check(counted(40, 20, 40, 20, 9), check));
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
