#include "obscura/localization/guided_tracks.h"

#include <map>

#include <gtest/gtest.h>

#include "obscura/estimators/absolute_pose.h"
#include "obscura/geometry/synthetic.h"
#include "obscura/localization/local_triangulation.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

// A query at the start of a path of three references 0.6 m apart, all looking the same
// way at points 4-7 m away: the layout in which E5+1 cannot tell the query's position
// along the path. Each scene point has a random descriptor, seen with a little noise.
struct PathScene {
  Camera camera{CameraModel::kPinhole, 640, 480, {500, 500, 320, 240}};
  Rigid3d query_from_world;
  std::vector<Rigid3d> reference_from_world;
  Features query;
  std::vector<Features> references;
  std::vector<std::map<int, int>> truth;  // per reference: query keypoint -> reference keypoint

  std::vector<GuidedReference> guided_references() const {
    std::vector<GuidedReference> result;
    for (size_t r = 0; r < references.size(); ++r) result.push_back({&camera, reference_from_world[r], &references[r]});
    return result;
  }
};

Rigid3d camera_at(double x) { return look_at({x, 0, 0}, {x, 5, 0}).to_rigid(); }

bool inside(const Camera& camera, const Eigen::Vector3d& in_camera, Eigen::Vector2d* pixel) {
  if (in_camera.z() <= 0) return false;
  *pixel = camera.project(in_camera);
  return pixel->x() > 0 && pixel->y() > 0 && pixel->x() < camera.width && pixel->y() < camera.height;
}

PathScene make_scene(uint64_t seed, int num_points) {
  Random random(seed);
  PathScene scene;
  scene.query_from_world = camera_at(0);
  for (const double x : {0.6, 1.2, 1.8}) scene.reference_from_world.push_back(camera_at(x));
  scene.references.resize(3);
  scene.truth.resize(3);
  scene.query.descriptors.create(0, 32, CV_32F);
  for (Features& reference : scene.references) reference.descriptors.create(0, 32, CV_32F);
  auto noisy = [&](const cv::Mat& descriptor) {
    cv::Mat copy = descriptor.clone();
    for (int k = 0; k < copy.cols; ++k) copy.at<float>(k) += static_cast<float>(0.02 * (random.uniform() - 0.5));
    return copy;
  };
  while (static_cast<int>(scene.query.size()) < num_points) {
    const Eigen::Vector3d point(4.5 * random.uniform() - 1.5, 4 + 3 * random.uniform(), 3 * random.uniform() - 1.5);
    Eigen::Vector2d in_query;
    if (!inside(scene.camera, scene.query_from_world * point, &in_query)) continue;
    cv::Mat descriptor(1, 32, CV_32F);
    for (int k = 0; k < 32; ++k) descriptor.at<float>(k) = static_cast<float>(random.uniform());
    const int query_keypoint = static_cast<int>(scene.query.size());
    scene.query.keypoints.push_back({static_cast<float>(in_query.x()), static_cast<float>(in_query.y())});
    scene.query.descriptors.push_back(noisy(descriptor));
    for (size_t r = 0; r < scene.references.size(); ++r) {
      Eigen::Vector2d pixel;
      if (!inside(scene.camera, scene.reference_from_world[r] * point, &pixel)) continue;
      Features& reference = scene.references[r];
      scene.truth[r][query_keypoint] = static_cast<int>(reference.size());
      reference.keypoints.push_back({static_cast<float>(pixel.x()), static_cast<float>(pixel.y())});
      reference.descriptors.push_back(noisy(descriptor));
    }
  }
  return scene;
}

std::vector<QueryObservation> guided_observations(const PathScene& scene, const Rigid3d& query_from_world,
                                                  int max_matches_per_reference = 0) {
  return match_tracks_along_epipolar_lines(scene.query, scene.camera, query_from_world, scene.guided_references(),
                                           {}, max_matches_per_reference);
}

// The reference keypoint an observation's reference pixel belongs to.
int reference_keypoint(const PathScene& scene, const QueryObservation& observation) {
  const Features& reference = scene.references[observation.reference];
  for (size_t k = 0; k < reference.size(); ++k) {
    if (Eigen::Vector2d(reference.keypoints[k].x, reference.keypoints[k].y) == observation.reference_point) {
      return static_cast<int>(k);
    }
  }
  return -1;
}

TEST(GuidedTracks, APoseWrongAlongThePathStillFindsTheTrueMatches) {
  const PathScene scene = make_scene(1, 300);
  const Rigid3d wrong = camera_at(-0.4);  // 40 cm back along the path
  const std::vector<QueryObservation> observations = guided_observations(scene, wrong);
  size_t visible = 0;
  for (const auto& truth : scene.truth) visible += truth.size();
  EXPECT_GE(observations.size(), 0.95 * static_cast<double>(visible));
  for (const QueryObservation& observation : observations) {
    ASSERT_GE(observation.reference, 0);
    ASSERT_LT(observation.reference, 3);
    const auto& truth = scene.truth[observation.reference];
    ASSERT_TRUE(truth.count(observation.query_keypoint));
    EXPECT_EQ(reference_keypoint(scene, observation), truth.at(observation.query_keypoint));
    const Keypoint& q = scene.query.keypoints[observation.query_keypoint];
    EXPECT_EQ(observation.query_point, Eigen::Vector2d(q.x, q.y));
  }
}

TEST(GuidedTracks, PointsTriangulatedFromTheTracksFixTheScale) {
  const PathScene scene = make_scene(2, 300);
  const Rigid3d wrong = camera_at(-0.4);
  std::vector<PosedReference> posed;
  for (const Rigid3d& pose : scene.reference_from_world) posed.push_back({&scene.camera, pose});
  const std::vector<QueryPoint3D> points =
      triangulate_query_tracks(build_query_tracks(guided_observations(scene, wrong), 5.0), posed, {});
  ASSERT_GE(points.size(), 100u);
  std::vector<Eigen::Vector2d> points2D;
  std::vector<Eigen::Vector3d> points3D;
  for (const QueryPoint3D& point : points) {
    points2D.push_back(point.query_point);
    points3D.push_back(point.point);
  }
  AbsolutePoseOptions options;
  options.ransac.max_error = 2.0;
  const PoseEstimate estimate = estimate_absolute_pose(scene.camera, points2D, points3D, options);
  ASSERT_TRUE(estimate.success) << estimate.failure_reason;
  EXPECT_LT(center_distance(estimate.cam_from_world, scene.query_from_world), 0.01);
  EXPECT_LT(rotation_distance_deg(estimate.cam_from_world, scene.query_from_world), 0.1);
  EXPECT_GT(center_distance(wrong, scene.query_from_world), 0.39);
}

TEST(GuidedTracks, KeepsTheMostConfidentMatchesPerReference) {
  const PathScene scene = make_scene(3, 200);
  const std::vector<QueryObservation> all = guided_observations(scene, scene.query_from_world);
  const std::vector<QueryObservation> limited = guided_observations(scene, scene.query_from_world, 20);
  EXPECT_EQ(limited.size(), 60u);
  for (int r = 0; r < 3; ++r) {
    float weakest_kept = 1, strongest_left = 0;
    for (const QueryObservation& o : limited) {
      if (o.reference == r) weakest_kept = std::min(weakest_kept, o.confidence);
    }
    std::vector<float> confidences;
    for (const QueryObservation& o : all) {
      if (o.reference == r) confidences.push_back(o.confidence);
    }
    std::sort(confidences.rbegin(), confidences.rend());
    ASSERT_GT(confidences.size(), 20u);
    strongest_left = confidences[20];
    EXPECT_GE(weakest_kept, strongest_left);
  }
}

TEST(GuidedTracks, AReferenceWithoutFeaturesIsAnError) {
  const PathScene scene = make_scene(4, 20);
  std::vector<GuidedReference> references = scene.guided_references();
  references[1].features = nullptr;
  EXPECT_THROW(match_tracks_along_epipolar_lines(scene.query, scene.camera, scene.query_from_world, references, {}, 0),
               Error);
  EXPECT_TRUE(match_tracks_along_epipolar_lines(scene.query, scene.camera, scene.query_from_world, {}, {}, 0).empty());
}

}  // namespace
}  // namespace obscura
