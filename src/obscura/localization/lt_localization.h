#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "obscura/estimators/pose_estimate.h"
#include "obscura/features/features.h"
#include "obscura/localization/candidates.h"
#include "obscura/localization/guided_tracks.h"
#include "obscura/localization/local_triangulation.h"
#include "obscura/localization/localize_options.h"
#include "obscura/localization/pose_hypothesis.h"
#include "obscura/localization/query_tracks.h"
#include "obscura/map/loaded_map.h"

namespace obscura {

// Local triangulation: the query's matches are linked into tracks through the query,
// triangulated from the references' known poses, and the pose estimated from those 2D-3D
// correspondences by P3P LO-RANSAC. With options.guided.lt_tracks (unset: for obfuscated
// maps), the query is then matched again along that pose's epipolar lines in every
// reference, and the pose from the points three references agree on replaces it when it
// passes the track check with more agreeing points (tracks_from_guided_matching says so);
// when it does not, once more along the lines of the pose those points gave.
// There, a pose with fewer than options.min_inliers inliers, but more than chance gives
// (fewest_inliers_beyond_chance), is answered only when that replacement happens.
// With `fallback_rotation` (the query's world-to-camera rotation from another estimate,
// E5+1's), a pose that is not localized or fails the track check is estimated once more
// from the same points with that rotation given: RANSAC then samples two points for the
// translation alone (AbsolutePoseOptions::known_rotation), and the completion must confirm
// the result as before. That pose is answered when it passes the track check.
PoseHypothesis localize_lt(const LoadedMap& map, const Camera& query_camera, const Features& query,
                           const std::vector<Candidate>& candidates, const LocalizeOptions& options,
                           const std::optional<Eigen::Matrix3d>& fallback_rotation = std::nullopt);

// The candidates' references with their known poses, in the candidates' order.
std::vector<PosedReference> posed_references(const LoadedMap& map, const std::vector<Candidate>& candidates);

// The candidates' references with their poses and features, for guided matching.
std::vector<GuidedReference> guided_references(const LoadedMap& map, const std::vector<Candidate>& candidates);

// Observations linked into tracks (triangulation.merge_radius_px) and triangulated.
std::vector<QueryPoint3D> triangulate_observations(const std::vector<QueryObservation>& observations,
                                                   const std::vector<PosedReference>& references,
                                                   const TrackTriangulationOptions& options);

// One round of track completion: `observations` and the query's matches again along the
// epipolar lines `guide` predicts in every reference (match_tracks_along_epipolar_lines),
// triangulated, and of those the points three references agree on (a wrong guided match
// still triangulates from two).
std::vector<QueryPoint3D> complete_tracks(const Features& query, const Camera& query_camera, const Rigid3d& guide,
                                          const std::vector<GuidedReference>& references,
                                          const std::vector<PosedReference>& posed, const LocalizeOptions& options,
                                          std::vector<QueryObservation> observations = {});

// P3P LO-RANSAC on query points triangulated from the references, with the localizer's
// reprojection threshold and RANSAC settings; the points' confidences order the PROSAC
// sampling.
PoseEstimate estimate_pose_from_points(const Camera& camera, const std::vector<QueryPoint3D>& points,
                                       const LocalizeOptions& options, int min_inliers,
                                       const std::optional<Eigen::Matrix3d>& known_rotation = std::nullopt);

}  // namespace obscura
