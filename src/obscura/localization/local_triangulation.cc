#include "obscura/localization/local_triangulation.h"

#include <limits>

#include "obscura/geometry/triangulation.h"

namespace obscura {
namespace {

// Reprojection error of `point` in one observation; infinite behind the camera.
double reprojection_error(const PosedReference& reference, const Eigen::Vector2d& pixel, const Eigen::Vector3d& point) {
  const Eigen::Vector3d in_camera = reference.cam_from_world * point;
  if (in_camera.z() <= 0) return std::numeric_limits<double>::infinity();
  return (reference.camera->project(in_camera) - pixel).norm();
}

TriangulatedPoint triangulate(const QueryTrack& track, const std::vector<PosedReference>& references,
                              const std::vector<size_t>& observations, const TriangulationOptions& options) {
  std::vector<TriangulationView> views;
  views.reserve(observations.size());
  for (const size_t o : observations) {
    const TrackObservation& observation = track.observations[o];
    const PosedReference& reference = references[observation.reference];
    views.push_back({reference.cam_from_world, reference.camera, observation.point});
  }
  return triangulate_point(views, options);
}

}  // namespace

std::vector<QueryPoint3D> triangulate_query_tracks(const std::vector<QueryTrack>& tracks,
                                                   const std::vector<PosedReference>& references,
                                                   const LocalTriangulationOptions& options) {
  TriangulationOptions triangulation;
  triangulation.min_angle_deg = options.min_angle_deg;
  std::vector<QueryPoint3D> points;
  for (const QueryTrack& track : tracks) {
    const size_t n = track.observations.size();
    if (n < 2) continue;

    auto supporters_of = [&](const Eigen::Vector3d& point) {
      std::vector<size_t> supporters;
      for (size_t o = 0; o < n; ++o) {
        const TrackObservation& observation = track.observations[o];
        if (reprojection_error(references[observation.reference], observation.point, point) <= options.max_error_px) {
          supporters.push_back(o);
        }
      }
      return supporters;
    };

    std::vector<size_t> best_supporters;
    for (size_t a = 0; a < n; ++a) {
      for (size_t b = a + 1; b < n; ++b) {
        const TriangulatedPoint pair = triangulate(track, references, {a, b}, triangulation);
        if (!pair.success()) continue;
        std::vector<size_t> supporters = supporters_of(pair.point);
        if (supporters.size() > best_supporters.size()) best_supporters = std::move(supporters);
      }
      if (best_supporters.size() == n) break;  // every observation agrees already
    }
    if (best_supporters.size() < 2) continue;
    const TriangulatedPoint refined = triangulate(track, references, best_supporters, triangulation);
    if (!refined.success()) continue;
    QueryPoint3D result;
    result.query_point = track.query_point;
    result.point = refined.point;
    for (size_t i = 0; i < best_supporters.size(); ++i) {
      if (refined.reprojection_errors[i] > options.max_error_px) continue;
      const TrackObservation& observation = track.observations[best_supporters[i]];
      result.references.push_back(observation.reference);
      result.reference_points.push_back(observation.point);
      result.confidence = std::max(result.confidence, observation.confidence);
    }
    if (result.references.size() < 2) continue;
    points.push_back(std::move(result));
  }
  return points;
}

}  // namespace obscura
