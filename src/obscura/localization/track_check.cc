#include "obscura/localization/track_check.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace obscura {

double epipolar_plane_spread_deg(const Eigen::Vector3d& center, const Eigen::Vector3d& ray,
                                 const std::vector<Eigen::Vector3d>& reference_centers) {
  double spread = 0;
  for (size_t i = 0; i < reference_centers.size(); ++i) {
    const Eigen::Vector3d normal_i = ray.cross(reference_centers[i] - center);
    for (size_t j = i + 1; j < reference_centers.size(); ++j) {
      const Eigen::Vector3d normal_j = ray.cross(reference_centers[j] - center);
      // Planes, not half-planes: the angle between their normals as lines. A centre on
      // the ray has no normal (it lies in every plane through the ray) and spans 0.
      spread = std::max(spread, std::atan2(normal_i.cross(normal_j).norm(), std::abs(normal_i.dot(normal_j))));
    }
  }
  return spread * 180.0 / M_PI;
}

namespace {

// The step between the two references nearest `center` (from the nearest to the next one
// whose centre differs from it); nothing with fewer than two distinct centres.
std::optional<Eigen::Vector3d> step_between_nearest_references(const Eigen::Vector3d& center,
                                                               const std::vector<PosedReference>& references) {
  std::vector<Eigen::Vector3d> centers;
  for (const PosedReference& reference : references) centers.push_back(reference.cam_from_world.center());
  std::stable_sort(centers.begin(), centers.end(), [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return (a - center).squaredNorm() < (b - center).squaredNorm();
  });
  for (size_t i = 1; i < centers.size(); ++i) {
    if (centers[i] != centers[0]) return centers[i] - centers[0];
  }
  return std::nullopt;
}

}  // namespace

TrackAgreement track_agreement(const Camera& query_camera, const Rigid3d& cam_from_world,
                               const std::vector<QueryPoint3D>& points,
                               const std::vector<PosedReference>& references, const TrackAgreementOptions& options) {
  TrackAgreement agreement;
  const double max_error2 = options.max_reprojection_error_px * options.max_reprojection_error_px;
  const Eigen::Vector3d center = cam_from_world.center();
  std::optional<Rigid3d> moved;  // the pose moved by one step of the map
  if (options.position_test) {
    if (const auto step = step_between_nearest_references(center, references)) {
      moved = Rigid3d::from_center(cam_from_world.rotation_matrix(), center + *step);
      agreement.map_step = step->norm();
      agreement.placing_agreeing = 0;
    }
  }
  std::vector<Eigen::Vector3d> reference_centers;
  for (const QueryPoint3D& point : points) {
    ++agreement.points;
    const Eigen::Vector3d in_query = cam_from_world * point.point;
    const bool agrees =
        in_query.z() > 0 && (query_camera.project(in_query) - point.query_point).squaredNorm() < max_error2;
    agreement.agreeing += agrees;
    if (options.min_epipolar_plane_angle_deg > 0) {
      const std::optional<Eigen::Vector3d> ray_in_camera = query_camera.unproject(point.query_point);
      if (!ray_in_camera) continue;
      const Eigen::Vector3d ray = cam_from_world.rotation.conjugate() * *ray_in_camera;
      reference_centers.clear();
      for (const int r : point.references) reference_centers.push_back(references[r].cam_from_world.center());
      if (epipolar_plane_spread_deg(center, ray, reference_centers) < options.min_epipolar_plane_angle_deg) continue;
    }
    ++agreement.constraining_points;
    agreement.constraining_agreeing += agrees;
    if (moved && agrees) {
      const Eigen::Vector3d from_moved = *moved * point.point;
      *agreement.placing_agreeing += from_moved.z() <= 0 || (query_camera.project(from_moved) -
                                                             query_camera.project(in_query)).squaredNorm() >= max_error2;
    }
  }
  return agreement;
}

TrackAgreementOptions track_agreement_options(const TrackCheckOptions& check, double max_reprojection_error_px,
                                              bool tracks_completed) {
  return {max_reprojection_error_px, tracks_completed ? check.min_epipolar_plane_angle_deg : 0.0,
          check.position_test};
}

void record_track_agreement(const TrackAgreement& agreement, PoseHypothesis* pose) {
  pose->num_tracks_checked = agreement.points;
  pose->num_tracks_agreeing = agreement.agreeing;
  pose->num_tracks_placing = agreement.placing_agreeing;
}

bool passes_track_check(const TrackAgreement& agreement, const TrackCheckOptions& check) {
  return agreement.constraining_points >= check.min_tracks &&
         agreement.constraining_agreeing >= check.min_agreement * static_cast<double>(agreement.constraining_points) &&
         (!agreement.placing_agreeing || *agreement.placing_agreeing >= check.min_tracks);
}

std::vector<QueryPoint3D> points_seen_by_three_references(std::vector<QueryPoint3D> points) {
  std::erase_if(points, [](const QueryPoint3D& point) { return point.references.size() < 3; });
  return points;
}

}  // namespace obscura
