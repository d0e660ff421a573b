#include "obscura/localization/track_check.h"

#include <algorithm>

namespace obscura {

TrackAgreement track_agreement(const Camera& query_camera, const Rigid3d& cam_from_world,
                               const std::vector<QueryPoint3D>& points, double max_reprojection_error_px) {
  TrackAgreement agreement;
  agreement.points = static_cast<int>(points.size());
  const double max_error2 = max_reprojection_error_px * max_reprojection_error_px;
  for (const QueryPoint3D& point : points) {
    const Eigen::Vector3d in_query = cam_from_world * point.point;
    if (in_query.z() <= 0) continue;
    agreement.agreeing += (query_camera.project(in_query) - point.query_point).squaredNorm() < max_error2;
  }
  return agreement;
}

bool passes_track_check(const TrackAgreement& agreement, const TrackCheckOptions& check) {
  return agreement.points >= check.min_tracks &&
         agreement.agreeing >= check.min_agreement * static_cast<double>(agreement.points);
}

std::vector<QueryPoint3D> points_seen_by_three_references(std::vector<QueryPoint3D> points) {
  std::erase_if(points, [](const QueryPoint3D& point) { return point.references.size() < 3; });
  return points;
}

}  // namespace obscura
