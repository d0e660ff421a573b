#include "obscura/localization/e5p1_localization.h"

#include <algorithm>
#include <string>

#include <fmt/format.h>

#include "obscura/estimators/semi_generalized_pose.h"
#include "obscura/localization/guided_tracks.h"
#include "obscura/localization/lt_localization.h"
#include "obscura/localization/track_check.h"

namespace obscura {
namespace {

struct E5p1Estimate {
  PoseHypothesis pose;
  // The inlier matches as observations for local triangulation (query keypoints set).
  std::vector<QueryObservation> inlier_observations;
};

E5p1Estimate estimate_e5p1(const LoadedMap& map, const Camera& query_camera, const Features& query,
                           const std::vector<Candidate>& candidates, const LocalizeOptions& options) {
  std::vector<ReferenceView> views;
  for (const Candidate& candidate : candidates) {
    const LoadedReference& reference = map.references[candidate.reference];
    ReferenceView view;
    view.cam_from_world = reference.cam_from_world;
    view.camera = reference.camera;
    add_matched_pixels(candidate.matches, query, reference.features, &view);
    views.push_back(std::move(view));
  }
  SemiGeneralizedPoseOptions pose_options;
  pose_options.ransac = stage_ransac(options.ransac, options.max_epipolar_error_px);
  pose_options.min_inliers = options.min_inliers;
  pose_options.scale = options.e5p1_scale;
  const PoseEstimate estimate = estimate_semi_generalized_pose(query_camera, views, pose_options);

  E5p1Estimate result;
  PoseHypothesis& pose = result.pose;
  pose.inlier_matches.resize(candidates.size());
  pose.num_inliers = estimate.num_inliers;
  pose.ransac = estimate.statistics;
  pose.localized = estimate.success;
  pose.reason = estimate.success ? "" : estimate.failure_reason;
  pose.cam_from_world = estimate.cam_from_world;
  if (!estimate.success) return result;
  for (size_t v = 0; v < candidates.size() && v < estimate.inliers.size(); ++v) {
    for (size_t m = 0; m < estimate.inliers[v].size(); ++m) {
      if (!estimate.inliers[v][m]) continue;
      const Match& match = candidates[v].matches[m];
      pose.inlier_matches[v].emplace_back(views[v].query_points[m], views[v].reference_points[m]);
      result.inlier_observations.push_back({static_cast<int>(v), views[v].query_points[m],
                                            views[v].reference_points[m], match.query, match.confidence});
    }
  }
  return result;
}

// Which part of the track check (track_check.h) rejected the pose.
std::string rejection_reason(const TrackAgreement& agreement, double min_epipolar_plane_angle_deg,
                             const LocalizeOptions& options) {
  const TrackCheckOptions& check = options.track_check;
  if (agreement.constraining_points < check.min_tracks) {
    return fmt::format("pose rejected: {} of the {} query points triangulated from the references are seen in "
                       "epipolar planes at least {} deg apart (need {})",
                       agreement.constraining_points, agreement.points, min_epipolar_plane_angle_deg,
                       check.min_tracks);
  }
  if (agreement.constraining_agreeing < check.min_agreement * agreement.constraining_points) {
    return fmt::format("pose rejected: {} of the {} query points triangulated from the references reproject within "
                       "{} px",
                       agreement.constraining_agreeing, agreement.constraining_points,
                       options.max_reprojection_error_px);
  }
  return fmt::format("pose rejected: {} of the {} query points that agree with it would reproject {} px or more away "
                     "if the query moved by the step between its two nearest references, {:.3g} (need {}): they "
                     "cannot place it",
                     agreement.placing_agreeing.value_or(0), agreement.constraining_agreeing,
                     options.max_reprojection_error_px, agreement.map_step, check.min_tracks);
}

struct TrackChecked {
  PoseHypothesis pose;
  bool accepted = false;
  bool refined = false;  // P3P on the points gave pose.cam_from_world
};

// The E5+1 pose checked against query points triangulated from the references alone
// (track_check.min_agreement), and with track_check.refine_pose re-estimated from them;
// not accepted when there are too few points or they reject the pose. Of completed tracks
// (`tracks_completed`), points whose references see the query ray in epipolar planes less than
// track_check.min_epipolar_plane_angle_deg apart are not counted (track_check.h); tracks
// of raw matches are counted in full: a raw match off the query ray but on its epipolar
// lines had to win the ratio test over the whole reference, not only over a band.
TrackChecked check_with_tracks(const Camera& query_camera, const std::vector<QueryPoint3D>& points,
                               const std::vector<PosedReference>& references, bool tracks_completed,
                               const PoseHypothesis& e5p1, const LocalizeOptions& options) {
  const TrackCheckOptions& check = options.track_check;
  TrackChecked checked{e5p1};
  PoseHypothesis& pose = checked.pose;
  pose.num_points3D = static_cast<int>(points.size());
  pose.num_tracks_checked = static_cast<int>(points.size());
  pose.num_tracks_agreeing = 0;
  pose.num_tracks_placing.reset();
  if (static_cast<int>(points.size()) < check.min_tracks) {
    // Matches seen in one reference only: the scale rests on a handful of matches.
    if (check.min_agreement <= 0) return checked;
    pose.localized = false;
    pose.rejected_by_track_check = true;
    pose.reason = fmt::format("pose rejected: only {} query points triangulated from the references (need {})",
                              points.size(), check.min_tracks);
    return checked;
  }
  if (check.refine_pose) {
    const PoseEstimate refined =
        estimate_pose_from_points(query_camera, points, options, std::min(options.min_inliers, check.min_tracks));
    if (refined.success) pose.cam_from_world = refined.cam_from_world;
    checked.refined = refined.success;
  }
  const TrackAgreementOptions counting =
      track_agreement_options(check, options.max_reprojection_error_px, tracks_completed);
  const TrackAgreement agreement = track_agreement(query_camera, pose.cam_from_world, points, references, counting);
  record_track_agreement(agreement, &pose);
  if (check.min_agreement > 0 && !passes_track_check(agreement, check)) {
    pose.localized = false;
    pose.rejected_by_track_check = true;
    pose.reason = rejection_reason(agreement, counting.min_epipolar_plane_angle_deg, options);
    return checked;
  }
  pose.support_points = points;
  checked.accepted = true;
  return checked;
}

// Matches again along the pose's epipolar lines (see guided_tracks.h for why that does not
// inherit E5+1's scale) and checks the E5+1 pose on the completed tracks. When their pose
// is rejected, a second round matches along the lines of the pose those points gave, whose
// scale no longer comes from E5+1.
PoseHypothesis check_with_guided_tracks(const LoadedMap& map, const Camera& query_camera, const Features& query,
                                        const std::vector<Candidate>& candidates,
                                        const std::vector<PosedReference>& posed, const E5p1Estimate& e5p1,
                                        const LocalizeOptions& options) {
  const std::vector<GuidedReference> references = guided_references(map, candidates);
  PoseHypothesis base = e5p1.pose;
  base.tracks_from_guided_matching = true;
  TrackChecked checked{base};
  Rigid3d guide = e5p1.pose.cam_from_world;
  for (int round = 0; round < 2; ++round) {
    const std::vector<QueryPoint3D> points =
        complete_tracks(query, query_camera, guide, references, posed, options, e5p1.inlier_observations);
    checked = check_with_tracks(query_camera, points, posed, /*tracks_completed=*/true, base, options);
    if (checked.accepted || !checked.refined) break;
    guide = checked.pose.cam_from_world;
  }
  return checked.pose;
}

}  // namespace

PoseHypothesis localize_e5p1(const LoadedMap& map, const Camera& query_camera, const Features& query,
                             const std::vector<Candidate>& candidates, const LocalizeOptions& options) {
  const E5p1Estimate e5p1 = estimate_e5p1(map, query_camera, query, candidates, options);
  const TrackCheckOptions& check = options.track_check;
  if (!e5p1.pose.localized || (check.min_agreement <= 0 && !check.refine_pose)) return e5p1.pose;

  // The tracks, from the pose's inlier matches only: outliers would add tracks that
  // disagree with any pose.
  const std::vector<PosedReference> posed = posed_references(map, candidates);
  const std::vector<QueryPoint3D> inlier_points =
      triangulate_observations(e5p1.inlier_observations, posed, options.triangulation);
  const TrackChecked from_inlier_tracks =
      check_with_tracks(query_camera, inlier_points, posed, /*tracks_completed=*/false, e5p1.pose, options);
  if (!options.guided.tracks) return from_inlier_tracks.pose;
  const PoseHypothesis from_guided_tracks =
      check_with_guided_tracks(map, query_camera, query, candidates, posed, e5p1, options);
  // Both poses rest on points triangulated from the references alone; as in RANSAC, the
  // one more of them agree with wins.
  if (from_inlier_tracks.accepted && (!from_guided_tracks.localized || from_guided_tracks.num_tracks_agreeing <=
                                                                           from_inlier_tracks.pose.num_tracks_agreeing)) {
    return from_inlier_tracks.pose;
  }
  return from_guided_tracks;
}

}  // namespace obscura
