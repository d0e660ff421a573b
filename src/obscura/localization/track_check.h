#pragma once

#include <optional>
#include <vector>

#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/local_triangulation.h"
#include "obscura/localization/localize_options.h"
#include "obscura/localization/pose_hypothesis.h"

namespace obscura {

// How many query points, triangulated from the references' known poses alone, a pose
// reprojects into the query within a threshold. The points do not depend on the pose, so
// the share that agrees with it tests the pose independently of how it was estimated
// (E5+1's epipolar errors, or LT's P3P on the same points).
//
// The check itself counts only the points that can test the pose (`constraining_*`). For
// tracks completed by matching along the pose's epipolar lines, those are the points
// whose references see the query ray in epipolar planes at least
// `min_epipolar_plane_angle_deg` apart. When the planes coincide (the reference centres
// lie in one plane with the query ray, as at the end of a camera path), every scene point
// in that plane lies on all of the ray's epipolar lines; matching in a band around those
// lines picks it up, and three references triangulate it consistently although it is not
// the query pixel's point. It disagrees with the right pose, and counting it would reject
// that pose for points that never constrained it. A raw match had to win its ratio test
// over the whole reference, so tracks of raw matches are checked in full (0).
//
// With `position_test`, the check also needs at least min_tracks of the agreeing points to
// place the pose: they would reproject at least the threshold away if the query moved,
// turned as the pose is, by one step of the map, the step between the two references
// nearest the pose. Points that barely move over such a step cannot tell where along it
// the query is, so they agree with a pose slid anywhere along that way. In a street the
// camera looks along its path, and points far down it barely move with the camera; a pose
// that agrees only with them has its position from the solver's draw, not from the points
// (docs/accuracy.md, "Poses the points cannot place"). The step is the map's own scale, so
// a query taken where a reference was is placed like any other.
//
// Poses are compared on all their points (`points`, `agreeing`).
struct TrackAgreement {
  int points = 0;
  int agreeing = 0;
  int constraining_points = 0;
  int constraining_agreeing = 0;
  // With the position test: the constraining agreeing points that place the pose, and the
  // length of the step they were moved by.
  std::optional<int> placing_agreeing;
  double map_step = 0;
  double share() const { return points > 0 ? static_cast<double>(agreeing) / points : 0.0; }
};

struct TrackAgreementOptions {
  double max_reprojection_error_px = 4.0;
  double min_epipolar_plane_angle_deg = 0.0;  // 0: every point passes
  bool position_test = false;                 // needs the references
};

TrackAgreement track_agreement(const Camera& query_camera, const Rigid3d& cam_from_world,
                               const std::vector<QueryPoint3D>& points,
                               const std::vector<PosedReference>& references, const TrackAgreementOptions& options);

// The track check's counting rules for its points: the epipolar-plane test only for tracks
// completed along a pose's epipolar lines (`tracks_completed`), the position test as
// `check` says.
TrackAgreementOptions track_agreement_options(const TrackCheckOptions& check, double max_reprojection_error_px,
                                              bool tracks_completed);

// Records the check's counts in `pose` (num_tracks_checked, _agreeing, _placing).
void record_track_agreement(const TrackAgreement& agreement, PoseHypothesis* pose);

// The largest angle (degrees) between the planes through the query ray (`center`,
// `ray`) and each of the point's reference centres: 0 when they all lie in one plane.
double epipolar_plane_spread_deg(const Eigen::Vector3d& center, const Eigen::Vector3d& ray,
                                 const std::vector<Eigen::Vector3d>& reference_centers);

// The track check: at least check.min_tracks constraining points, at least
// check.min_agreement of them agreeing, and with the position test at least
// check.min_tracks of those placing the pose.
bool passes_track_check(const TrackAgreement& agreement, const TrackCheckOptions& check);

// Points that three or more references agree on. When the reference centres and the
// query's are nearly collinear, the query ray's epipolar planes in all references nearly
// coincide, so two references triangulate any pair of matches on those lines, right or
// wrong, into a point; a third reference that sees the point where the first two put it
// is a test that does not depend on the query pose.
std::vector<QueryPoint3D> points_seen_by_three_references(std::vector<QueryPoint3D> points);

}  // namespace obscura
