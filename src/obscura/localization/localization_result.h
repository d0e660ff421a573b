#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/localize_options.h"
#include "obscura/localization/pose_hypothesis.h"
#include "obscura/localization/pose_uncertainty.h"

namespace obscura {

// One reference used for a query.
struct ReferenceOutcome {
  std::string name;
  float retrieval_score = 0;
  // With re-ranking: whether the two-view verification passed, and the median parallax
  // (degrees) of its inliers.
  bool verified = false;
  int verified_inliers = 0;
  double median_parallax_deg = 0;
  int matches = 0;
  int inliers = 0;
  InlierMatches inlier_matches;  // for reports
  // Every match with this reference as (query pixel, reference pixel), inliers or not:
  // what a judge holding the true poses needs to tell a matching failure from a pose
  // stage's (eval's true matches).
  InlierMatches matched_points;
};

struct StageTimings {
  // descriptor: the query's global descriptor when the localizer computes it (what a
  // client does in the service); retrieve: the search of the map's index. rerank: the
  // two-view verification of the matched shortlist (the shortlist's matching is in
  // match). With several threads stages may overlap: the descriptor is computed beside
  // obfuscation and extraction, and its time is then the part not hidden behind them.
  double obfuscate_ms = 0, descriptor_ms = 0, extract_ms = 0, retrieve_ms = 0, match_ms = 0, rerank_ms = 0,
         pose_ms = 0, total_ms = 0;
};

// What the segment refinement used and whether it changed the pose.
struct RefinementReport {
  PoseRefinement method = PoseRefinement::kNone;
  int centroid_matches = 0;
  int centroid_inliers = 0;
  bool applied = false;
  std::string skipped;  // why it did not run; empty when it did
};

struct LocalizationResult {
  bool localized = false;
  std::string reason;            // why not, when !localized
  Rigid3d cam_from_world;
  int num_inliers = 0;
  RansacStatistics ransac;       // of the pose estimator that gave the pose, or failed last
  PoseSolver solver = PoseSolver::kE5p1;  // which solver gave the pose (e5p1 or lt)
  double confidence = 0;         // pose_confidence.h: in [0, 1], 0 when not localized
  // The pose's covariance from the points it was estimated from (pose_uncertainty.h).
  // Nothing when not localized, without such points, or after a segment refinement moved
  // the pose (it describes the points' pose, not the refined one).
  std::optional<PoseUncertainty> uncertainty;
  // With the joint refinement (joint_refinement.h): the points and the other matches it
  // used; 0 and 0 where it had too few points to run.
  struct JointRefinementReport {
    int points = 0;
    int matches = 0;
  };
  std::optional<JointRefinementReport> joint_refinement;
  int num_points3D = 0;          // LT, and E5+1 with the track check: triangulated tracks
  int num_tracks_checked = 0;    // the track check's points (see PoseHypothesis)
  int num_tracks_agreeing = 0;   // of those, the ones the pose reprojects
  std::optional<int> num_tracks_placing;  // of those, the ones that place it (position test)
  bool tracks_from_guided_matching = false;  // E5+1: the tracks were completed by guided matching
  std::string solver_fallback;   // e5p1+lt: "lt (e5p1: why it failed)" when LT gave the pose
  std::vector<ReferenceOutcome> references;
  // Every reference retrieved (and re-ranked), best first, before those with too few
  // matches were dropped from `references` (which lists the rest in the same order).
  std::vector<std::string> retrieved;
  StageTimings timings;
  cv::Mat obfuscated_query;      // the image the query was matched as
  // Not localized because the track check rejected E5+1's pose: that pose, for judging the
  // check against ground truth (eval's rejected_pose_error). Not an answer.
  std::optional<Rigid3d> rejected_cam_from_world;
  // With a refinement: the pose before it (equal to cam_from_world when the refinement
  // found too little to work with), and what it used.
  std::optional<Rigid3d> unrefined_cam_from_world;
  std::optional<RefinementReport> refinement;
};

}  // namespace obscura
