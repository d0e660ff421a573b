#include "obscura/localization/localize_options.h"

#include <algorithm>

#include "obscura/util/error.h"

namespace obscura {

PoseSolver parse_pose_solver(const std::string& name, const std::string& field) {
  if (name == "e5p1") return PoseSolver::kE5p1;
  if (name == "lt") return PoseSolver::kLocalTriangulation;
  if (name == "e5p1+lt") return PoseSolver::kE5p1ThenLt;
  fail("{}: expected e5p1, lt or e5p1+lt, got '{}'", field, name);
}

std::string pose_solver_name(PoseSolver solver) {
  switch (solver) {
    case PoseSolver::kLocalTriangulation: return "lt";
    case PoseSolver::kE5p1ThenLt: return "e5p1+lt";
    case PoseSolver::kE5p1: break;
  }
  return "e5p1";
}

PoseRefinement parse_pose_refinement(const std::string& name, const std::string& field) {
  if (name == "none") return PoseRefinement::kNone;
  if (name == "segments") return PoseRefinement::kSegments;
  if (name == "segments+features") return PoseRefinement::kSegmentsAndFeatures;
  fail("{}: expected none, segments or segments+features, got '{}'", field, name);
}

std::string pose_refinement_name(PoseRefinement refinement) {
  switch (refinement) {
    case PoseRefinement::kSegments: return "segments";
    case PoseRefinement::kSegmentsAndFeatures: return "segments+features";
    case PoseRefinement::kNone: break;
  }
  return "none";
}

void RerankOptions::check(int top_k) const {
  if (shortlist < 0) fail("rerank.shortlist: expected >= 0, got {}", shortlist);
  if (shortlist != 0 && shortlist < top_k) {
    fail("rerank.shortlist: expected 0 (top_k) or at least top_k ({}), got {}", top_k, shortlist);
  }
  if (min_inliers < 5) fail("rerank.min_inliers: expected >= 5, got {}", min_inliers);
}

void MatchingOptions::check() const {
  if (matches_per_pair < 0) fail("matching.matches_per_pair: expected >= 0 (0: all), got {}", matches_per_pair);
  if (min_matches_per_reference < 1) {
    fail("matching.min_matches_per_reference: expected >= 1, got {}", min_matches_per_reference);
  }
}

void TrackTriangulationOptions::check() const {
  if (!(merge_radius_px >= 0)) fail("triangulation.merge_radius_px: expected >= 0, got {}", merge_radius_px);
  if (!(gates.min_angle_deg >= 0)) fail("triangulation.gates.min_angle_deg: expected >= 0, got {}", gates.min_angle_deg);
  if (!(gates.max_error_px > 0)) fail("triangulation.gates.max_error_px: expected > 0, got {}", gates.max_error_px);
}

void TrackCheckOptions::check() const {
  if (!(min_agreement >= 0 && min_agreement <= 1)) {
    fail("track_check.min_agreement: expected a fraction in [0, 1], got {}", min_agreement);
  }
  if (min_tracks < 1) fail("track_check.min_tracks: expected >= 1, got {}", min_tracks);
  if (!(min_epipolar_plane_angle_deg >= 0 && min_epipolar_plane_angle_deg < 90)) {
    fail("track_check.min_epipolar_plane_angle_deg: expected degrees in [0, 90), got {}",
         min_epipolar_plane_angle_deg);
  }
}

void GuidedOptions::check() const {
  if (rounds < 0) fail("guided.rounds: expected >= 0, got {}", rounds);
  if (!(matching.max_epipolar_distance_px > 0)) {
    fail("guided.matching.max_epipolar_distance_px: expected > 0, got {}", matching.max_epipolar_distance_px);
  }
  if (!(matching.ratio > 0 && matching.ratio <= 1)) {
    fail("guided.matching.ratio: expected in (0, 1], got {}", matching.ratio);
  }
}

void RefinementOptions::check() const {
  if (!(max_error_px > 0)) fail("refinement.max_error_px: expected > 0, got {}", max_error_px);
  segment_matching.check();
}

void LocalizeOptions::check() const {
  if (top_k < 1) fail("top_k: expected >= 1, got {}", top_k);
  rerank.check(top_k);
  matching.check();
  if (!(max_epipolar_error_px > 0)) fail("max_epipolar_error_px: expected > 0, got {}", max_epipolar_error_px);
  if (!(max_reprojection_error_px > 0)) {
    fail("max_reprojection_error_px: expected > 0, got {}", max_reprojection_error_px);
  }
  triangulation.check();
  if (min_inliers < 3) fail("min_inliers: expected >= 3, got {}", min_inliers);
  if (ransac.max_iterations < 1) fail("ransac.max_iterations: expected >= 1, got {}", ransac.max_iterations);
  if (ransac.min_iterations < 0) fail("ransac.min_iterations: expected >= 0, got {}", ransac.min_iterations);
  stage_ransac(ransac, max_epipolar_error_px).check();
  track_check.check();
  guided.check();
  refinement.check();
  if (threads < 1 || threads > 256) fail("threads: expected 1..256, got {}", threads);
}

int references_retrieved(const LocalizeOptions& options) {
  return options.rerank.score ? std::max(options.top_k, options.rerank.shortlist) : options.top_k;
}

RansacOptions stage_ransac(const RansacOptions& ransac, double max_error) {
  RansacOptions stage = ransac;
  stage.max_error = max_error;
  stage.min_iterations = std::min(ransac.min_iterations, ransac.max_iterations);
  return stage;
}

}  // namespace obscura
