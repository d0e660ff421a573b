#include "obscura/localization/lt_localization.h"

#include <fmt/format.h>

#include "obscura/estimators/absolute_pose.h"
#include "obscura/estimators/chance_inliers.h"
#include "obscura/localization/track_check.h"

namespace obscura {

std::vector<PosedReference> posed_references(const LoadedMap& map, const std::vector<Candidate>& candidates) {
  std::vector<PosedReference> posed;
  for (const Candidate& candidate : candidates) {
    const LoadedReference& reference = map.references[candidate.reference];
    posed.push_back({&reference.camera, reference.cam_from_world});
  }
  return posed;
}

std::vector<GuidedReference> guided_references(const LoadedMap& map, const std::vector<Candidate>& candidates) {
  std::vector<GuidedReference> guided;
  for (const Candidate& candidate : candidates) {
    const LoadedReference& reference = map.references[candidate.reference];
    guided.push_back({&reference.camera, reference.cam_from_world, &reference.features});
  }
  return guided;
}

std::vector<QueryPoint3D> triangulate_observations(const std::vector<QueryObservation>& observations,
                                                   const std::vector<PosedReference>& references,
                                                   const TrackTriangulationOptions& options) {
  return triangulate_query_tracks(build_query_tracks(observations, options.merge_radius_px), references,
                                  options.gates);
}

std::vector<QueryPoint3D> complete_tracks(const Features& query, const Camera& query_camera, const Rigid3d& guide,
                                          const std::vector<GuidedReference>& references,
                                          const std::vector<PosedReference>& posed, const LocalizeOptions& options,
                                          std::vector<QueryObservation> observations) {
  const std::vector<QueryObservation> guided = match_tracks_along_epipolar_lines(
      query, query_camera, guide, references, options.guided.matching, options.matching.matches_per_pair,
      options.threads);
  observations.insert(observations.end(), guided.begin(), guided.end());
  return points_seen_by_three_references(triangulate_observations(observations, posed, options.triangulation));
}

PoseEstimate estimate_pose_from_points(const Camera& camera, const std::vector<QueryPoint3D>& points,
                                       const LocalizeOptions& options, int min_inliers,
                                       const std::optional<Eigen::Matrix3d>& known_rotation) {
  std::vector<Eigen::Vector2d> points2D;
  std::vector<Eigen::Vector3d> points3D;
  std::vector<float> scores;
  for (const QueryPoint3D& point : points) {
    points2D.push_back(point.query_point);
    points3D.push_back(point.point);
    scores.push_back(point.confidence);
  }
  AbsolutePoseOptions pose_options;
  pose_options.ransac = stage_ransac(options.ransac, options.max_reprojection_error_px);
  pose_options.min_inliers = min_inliers;
  pose_options.known_rotation = known_rotation;
  return estimate_absolute_pose(camera, points2D, points3D, pose_options, scores);
}

namespace {

// LT triangulates from every match, so its points carry the outliers' noise. Matching
// again along the epipolar lines of its pose finds the query's true partners among
// look-alikes, and points three references agree on do not depend on that pose
// (guided_tracks.h): P3P on them gives a pose that competes with LT's by its support.
// When that pose does not win, a second round matches along its lines, as E5+1's
// completion does: it no longer rests on LT's noisy points, so where LT's pose was too
// far off for the true partners to fall in the band, its lines may be near enough.
void complete_tracks_along_epipolar_lines(const LoadedMap& map, const Camera& query_camera, const Features& query,
                                          const std::vector<Candidate>& candidates,
                                          const std::vector<PosedReference>& posed, const LocalizeOptions& options,
                                          PoseHypothesis* pose) {
  const std::vector<GuidedReference> references = guided_references(map, candidates);
  Rigid3d guide = pose->cam_from_world;
  for (int round = 0; round < 2; ++round) {
    const std::vector<QueryPoint3D> points = complete_tracks(query, query_camera, guide, references, posed, options);
    if (static_cast<int>(points.size()) < options.track_check.min_tracks) return;
    const PoseEstimate estimate = estimate_pose_from_points(query_camera, points, options, options.min_inliers);
    if (!estimate.success) return;
    const TrackAgreement agreement =
        track_agreement(query_camera, estimate.cam_from_world, points, posed,
                        track_agreement_options(options.track_check, options.max_reprojection_error_px,
                                                /*tracks_completed=*/true));
    if (passes_track_check(agreement, options.track_check) && agreement.agreeing > pose->num_tracks_agreeing) {
      pose->cam_from_world = estimate.cam_from_world;
      record_track_agreement(agreement, pose);
      pose->support_points = points;
      pose->tracks_pass_check = true;
      pose->tracks_from_guided_matching = true;
      return;
    }
    guide = estimate.cam_from_world;
  }
}

// Whether RANSAC's best pose has more inliers among `num_points` than chance explains
// (chance_inliers.h), success or not.
bool inliers_beyond_chance(const PoseEstimate& estimate, size_t num_points, int sample_size, const Camera& camera,
                           double max_error_px) {
  if (estimate.inliers.empty()) return false;  // RANSAC found no pose at all
  const double chance = reprojection_inlier_probability(max_error_px, camera.width, camera.height);
  return estimate.num_inliers >= fewest_inliers_beyond_chance(static_cast<int>(num_points), sample_size, chance);
}

// LT's pose from its triangulated points (P3P, or the translation alone under
// `known_rotation`), completed along its epipolar lines where the map's images are
// obfuscated (options.guided.lt_tracks unset) or where asked.
PoseHypothesis pose_from_points(const LoadedMap& map, const Camera& query_camera, const Features& query,
                                const std::vector<Candidate>& candidates, const std::vector<PosedReference>& posed,
                                const std::vector<QueryPoint3D>& points, const LocalizeOptions& options,
                                const std::optional<Eigen::Matrix3d>& known_rotation) {
  PoseHypothesis pose;
  pose.solver = PoseSolver::kLocalTriangulation;
  pose.inlier_matches.resize(candidates.size());
  pose.num_points3D = static_cast<int>(points.size());
  if (points.size() < 3) {
    pose.reason = fmt::format("too few triangulated points: {} (need matches of one query point in two references)",
                              points.size());
    return pose;
  }
  const PoseEstimate estimate =
      estimate_pose_from_points(query_camera, points, options, options.min_inliers, known_rotation);
  pose.num_inliers = estimate.num_inliers;
  pose.ransac = estimate.statistics;
  pose.reason = estimate.failure_reason;
  const bool completes = options.guided.lt_tracks.value_or(map.scheme.method != "original");
  // RANSAC's best pose with fewer than min_inliers inliers is kept as a hypothesis for the
  // completion when chance does not explain its inliers; the completion answers it only
  // with a pose that the points three references agree on support. On wide baselines few
  // raw matches are right, but along the right pose's epipolar lines many more are found.
  const int sample_size = known_rotation ? kKnownRotationSampleSize : kP3PSampleSize;
  const bool hypothesis =
      estimate.success || (completes && inliers_beyond_chance(estimate, points.size(), sample_size, query_camera,
                                                              options.max_reprojection_error_px));
  if (!hypothesis) return pose;
  for (size_t p = 0; p < points.size(); ++p) {
    if (!estimate.inliers[0][p]) continue;
    for (size_t r = 0; r < points[p].references.size(); ++r) {
      pose.inlier_matches[points[p].references[r]].emplace_back(points[p].query_point, points[p].reference_points[r]);
    }
  }
  pose.cam_from_world = estimate.cam_from_world;
  // LT's own inliers agree with its pose by construction; the points three references
  // agree on test it as E5+1's track check tests E5+1's.
  const TrackAgreement agreement =
      track_agreement(query_camera, pose.cam_from_world, points_seen_by_three_references(points), posed,
                      track_agreement_options(options.track_check, options.max_reprojection_error_px,
                                              /*tracks_completed=*/false));
  record_track_agreement(agreement, &pose);
  pose.support_points = points;
  pose.tracks_pass_check = estimate.success && passes_track_check(agreement, options.track_check);
  if (completes) complete_tracks_along_epipolar_lines(map, query_camera, query, candidates, posed, options, &pose);
  pose.localized = estimate.success || pose.tracks_from_guided_matching;
  if (pose.localized) {
    pose.reason.clear();
  } else {
    pose.reason += "; matching again along that pose's epipolar lines found no pose that passes the track check";
    pose.inlier_matches.assign(candidates.size(), {});
  }
  return pose;
}

}  // namespace

PoseHypothesis localize_lt(const LoadedMap& map, const Camera& query_camera, const Features& query,
                           const std::vector<Candidate>& candidates, const LocalizeOptions& options,
                           const std::optional<Eigen::Matrix3d>& fallback_rotation) {
  std::vector<QueryObservation> observations;
  for (size_t c = 0; c < candidates.size(); ++c) {
    const Features& reference = map.references[candidates[c].reference].features;
    for (const Match& match : candidates[c].matches) {
      const Keypoint& q = query.keypoints[match.query];
      const Keypoint& r = reference.keypoints[match.reference];
      observations.push_back({static_cast<int>(c), Eigen::Vector2d(q.x, q.y), Eigen::Vector2d(r.x, r.y), match.query,
                              match.confidence});
    }
  }
  const std::vector<PosedReference> posed = posed_references(map, candidates);
  const std::vector<QueryPoint3D> points = triangulate_observations(observations, posed, options.triangulation);
  PoseHypothesis pose = pose_from_points(map, query_camera, query, candidates, posed, points, options, std::nullopt);
  if (!fallback_rotation || (pose.localized && pose.tracks_pass_check)) return pose;
  PoseHypothesis seeded =
      pose_from_points(map, query_camera, query, candidates, posed, points, options, fallback_rotation);
  return seeded.localized && seeded.tracks_pass_check ? seeded : pose;
}

}  // namespace obscura
