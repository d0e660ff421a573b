#include "obscura/features/epipolar_error.h"

#include <cmath>
#include <limits>

#include "obscura/geometry/skew.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

Eigen::Matrix3d ideal_intrinsics(const Camera& camera) {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = camera.focal_x();
  K(1, 1) = camera.focal_y();
  K(0, 2) = camera.principal_x();
  K(1, 2) = camera.principal_y();
  return K;
}

}  // namespace

EpipolarError::EpipolarError(const Camera& camera1, const Rigid3d& cam1_from_world,
                             const Camera& camera2, const Rigid3d& cam2_from_world)
    : camera1_(camera1), camera2_(camera2) {
  camera1_.validate();
  camera2_.validate();
  const Rigid3d cam2_from_cam1 = cam2_from_world * cam1_from_world.inverse();
  if (cam2_from_cam1.translation.norm() < 1e-12) {
    fail("epipolar geometry needs two distinct camera centres");
  }
  const Eigen::Matrix3d essential = skew(cam2_from_cam1.translation) * cam2_from_cam1.rotation_matrix();
  fundamental_ = ideal_intrinsics(camera2_).inverse().transpose() * essential *
                 ideal_intrinsics(camera1_).inverse();
}

std::optional<Eigen::Vector3d> EpipolarError::ideal_pixel(const Camera& camera,
                                                          const Eigen::Vector2d& p) const {
  if (!camera.has_distortion()) return p.homogeneous();
  const std::optional<Eigen::Vector2d> normalized = camera.pixel_to_normalized(p);
  if (!normalized) return std::nullopt;
  return (ideal_intrinsics(camera) * normalized->homogeneous()).eval();
}

std::optional<double> EpipolarError::sampson_distance(const Eigen::Vector2d& p1,
                                                      const Eigen::Vector2d& p2) const {
  const std::optional<Eigen::Vector3d> x1 = ideal_pixel(camera1_, p1);
  const std::optional<Eigen::Vector3d> x2 = ideal_pixel(camera2_, p2);
  if (!x1 || !x2) return std::nullopt;
  const Eigen::Vector3d Fx1 = fundamental_ * *x1;
  const Eigen::Vector3d Ftx2 = fundamental_.transpose() * *x2;
  const double residual = x2->dot(Fx1);
  const double denominator = Fx1.head<2>().squaredNorm() + Ftx2.head<2>().squaredNorm();
  if (denominator <= 0) return std::nullopt;
  return std::abs(residual) / std::sqrt(denominator);
}

std::vector<double> EpipolarError::match_distances(const Features& features1,
                                                   const Features& features2,
                                                   const std::vector<Match>& matches) const {
  check_matches(matches, features1.size(), features2.size(), "matches");
  std::vector<double> distances;
  distances.reserve(matches.size());
  for (const Match& m : matches) {
    const Keypoint& a = features1.keypoints[m.query];
    const Keypoint& b = features2.keypoints[m.reference];
    const std::optional<double> d = sampson_distance(a.position(), b.position());
    distances.push_back(d ? *d : std::numeric_limits<double>::infinity());
  }
  return distances;
}

}  // namespace obscura
