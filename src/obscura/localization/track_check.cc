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

TrackAgreement track_agreement(const Camera& query_camera, const Rigid3d& cam_from_world,
                               const std::vector<QueryPoint3D>& points, double max_reprojection_error_px) {
  return track_agreement(query_camera, cam_from_world, points, max_reprojection_error_px, {}, 0.0);
}

TrackAgreement track_agreement(const Camera& query_camera, const Rigid3d& cam_from_world,
                               const std::vector<QueryPoint3D>& points, double max_reprojection_error_px,
                               const std::vector<PosedReference>& references, double min_epipolar_plane_angle_deg) {
  TrackAgreement agreement;
  const double max_error2 = max_reprojection_error_px * max_reprojection_error_px;
  const Eigen::Vector3d center = cam_from_world.center();
  std::vector<Eigen::Vector3d> reference_centers;
  for (const QueryPoint3D& point : points) {
    ++agreement.points;
    const Eigen::Vector3d in_query = cam_from_world * point.point;
    const bool agrees =
        in_query.z() > 0 && (query_camera.project(in_query) - point.query_point).squaredNorm() < max_error2;
    agreement.agreeing += agrees;
    if (min_epipolar_plane_angle_deg > 0) {
      const std::optional<Eigen::Vector3d> ray_in_camera = query_camera.unproject(point.query_point);
      if (!ray_in_camera) continue;
      const Eigen::Vector3d ray = cam_from_world.rotation.conjugate() * *ray_in_camera;
      reference_centers.clear();
      for (const int r : point.references) reference_centers.push_back(references[r].cam_from_world.center());
      if (epipolar_plane_spread_deg(center, ray, reference_centers) < min_epipolar_plane_angle_deg) continue;
    }
    ++agreement.constraining_points;
    agreement.constraining_agreeing += agrees;
  }
  return agreement;
}

bool passes_track_check(const TrackAgreement& agreement, const TrackCheckOptions& check) {
  return agreement.constraining_points >= check.min_tracks &&
         agreement.constraining_agreeing >= check.min_agreement * static_cast<double>(agreement.constraining_points);
}

std::vector<QueryPoint3D> points_seen_by_three_references(std::vector<QueryPoint3D> points) {
  std::erase_if(points, [](const QueryPoint3D& point) { return point.references.size() < 3; });
  return points;
}

}  // namespace obscura
