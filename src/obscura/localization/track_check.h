#pragma once

#include <vector>

#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/local_triangulation.h"
#include "obscura/localization/localize_options.h"

namespace obscura {

// How many query points, triangulated from the references' known poses alone, a pose
// reprojects into the query within a threshold. The points do not depend on the pose, so
// the share that agrees with it tests the pose independently of how it was estimated
// (E5+1's epipolar errors, or LT's P3P on the same points).
//
// The check itself counts only the points that can test the pose (`constraining_*`). For
// tracks completed by matching along the pose's epipolar lines (the overload with the
// references the points' indices name), those are the points whose references see the
// query ray in epipolar planes at least `min_epipolar_plane_angle_deg` apart. When the planes coincide (the reference
// centres lie in one plane with the query ray, as at the end of a camera path), every
// scene point in that plane lies on all of the ray's epipolar lines; matching in a band
// around those lines picks it up, and three references triangulate it consistently
// although it is not the query pixel's point. It disagrees with the right pose, and
// counting it would reject that pose for points that never constrained it. A raw match
// had to win its ratio test over the whole reference, so tracks of raw matches are
// checked in full (0). Poses are compared on all their points (`points`, `agreeing`).
struct TrackAgreement {
  int points = 0;
  int agreeing = 0;
  int constraining_points = 0;
  int constraining_agreeing = 0;
  double share() const { return points > 0 ? static_cast<double>(agreeing) / points : 0.0; }
};

TrackAgreement track_agreement(const Camera& query_camera, const Rigid3d& cam_from_world,
                               const std::vector<QueryPoint3D>& points, double max_reprojection_error_px);
TrackAgreement track_agreement(const Camera& query_camera, const Rigid3d& cam_from_world,
                               const std::vector<QueryPoint3D>& points, double max_reprojection_error_px,
                               const std::vector<PosedReference>& references, double min_epipolar_plane_angle_deg);

// The largest angle (degrees) between the planes through the query ray (`center`,
// `ray`) and each of the point's reference centres: 0 when they all lie in one plane.
double epipolar_plane_spread_deg(const Eigen::Vector3d& center, const Eigen::Vector3d& ray,
                                 const std::vector<Eigen::Vector3d>& reference_centers);

// The track check: at least check.min_tracks constraining points, and at least
// check.min_agreement of them agreeing.
bool passes_track_check(const TrackAgreement& agreement, const TrackCheckOptions& check);

// Points that three or more references agree on. When the reference centres and the
// query's are nearly collinear, the query ray's epipolar planes in all references nearly
// coincide, so two references triangulate any pair of matches on those lines, right or
// wrong, into a point; a third reference that sees the point where the first two put it
// is a test that does not depend on the query pose.
std::vector<QueryPoint3D> points_seen_by_three_references(std::vector<QueryPoint3D> points);

}  // namespace obscura
