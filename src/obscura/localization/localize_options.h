#pragma once

#include <optional>
#include <string>

#include "obscura/estimators/ransac_options.h"
#include "obscura/estimators/semi_generalized_pose.h"
#include "obscura/localization/guided_matching.h"
#include "obscura/localization/local_triangulation.h"
#include "obscura/localization/segment_matching.h"
#include "obscura/retrieval/reranking.h"

namespace obscura {

enum class PoseSolver {
  kE5p1,                // semi-generalized relative pose (E5+1) LO-RANSAC
  kLocalTriangulation,  // triangulate from the references, then P3P LO-RANSAC
  // E5+1, and where its pose is rejected, LT's pose when it passes the same track check
  // (no pose lost that a solver could give; the result says which solver gave it).
  kE5p1ThenLt,
};
// Throws naming `field` when `name` is not "e5p1", "lt" or "e5p1+lt".
PoseSolver parse_pose_solver(const std::string& name, const std::string& field = "solver");
std::string pose_solver_name(PoseSolver solver);

// What refines the pose after it was estimated from the local feature matches.
enum class PoseRefinement {
  kNone,
  // Segment schemes: one match between the centroids of each pair of corresponding query
  // and reference segments (see segment_matching.h); the pose is refined on those alone.
  kSegments,
  // The centroid matches added to the feature inliers in a final local optimisation.
  kSegmentsAndFeatures,
};
// "none" | "segments" | "segments+features"
PoseRefinement parse_pose_refinement(const std::string& name, const std::string& field = "refinement.method");
std::string pose_refinement_name(PoseRefinement refinement);

// Second retrieval stage (retrieval/reranking.h): the first `shortlist` references by
// global similarity (0: top_k) are matched with the query, verified by a two-view
// relative pose (Sampson error within max_epipolar_error_px, `min_inliers` inliers) and
// ordered by `score`; the first top_k are used. No score: the global order. With the
// shortlist at top_k this reorders (for reports and evaluation) the references the
// localizer matches anyway, for a few milliseconds of RANSAC each, and leaves the pose
// as it is; a longer shortlist costs its extra matching.
struct RerankOptions {
  std::optional<RerankScore> score = RerankScore::kParallax;
  int shortlist = 0;
  int min_inliers = 15;
  void check(int top_k) const;
};

struct MatchingOptions {
  int matches_per_pair = 1024;        // most confident matches kept per pair (the paper's 1024; 0: all)
  int min_matches_per_reference = 8;  // references with fewer matches are not used
  void check() const;
};

// Local triangulation (LT, and E5+1's tracks): query points within merge_radius_px form
// one track (dense matches; sparse keypoints are linked by identity), and the gates of
// the triangulation.
struct TrackTriangulationOptions {
  double merge_radius_px = 5.0;
  LocalTriangulationOptions gates;  // min_angle_deg, max_error_px
  void check() const;
};

// E5+1 fixes the query's scale from epipolar geometry alone, which is weak when the
// reference centres lie near a line through the query: a wrong pose can explain the
// matches. Query keypoints matched in two references are triangulated from the
// references' poses alone; fewer than `min_tracks` such points, or fewer than
// `min_agreement` of them reprojecting into the query within max_reprojection_error_px,
// rejects the pose (min_agreement 0: no check). With `refine_pose`, when at least
// min_tracks points exist, the pose is re-estimated from them by P3P LO-RANSAC (the
// E5+1 inliers filter the matches, the points fix the scale). Of the tracks completed by
// matching along a pose's epipolar lines, only points whose references see the query ray
// in epipolar planes at least `min_epipolar_plane_angle_deg` apart are counted. With
// `position_test`, min_tracks of the agreeing points must also place the pose: reproject
// elsewhere if the query moved by the step between its two nearest references
// (track_check.h says why, for both).
struct TrackCheckOptions {
  double min_agreement = 0.5;
  int min_tracks = 10;
  double min_epipolar_plane_angle_deg = 2.0;
  bool position_test = true;
  bool refine_pose = true;
  void check() const;
};

// Matching again along the epipolar lines of a pose found (guided_matching.h).
struct GuidedOptions {
  // E5+1: match the query along the E5+1 pose's epipolar lines in every reference
  // (guided_tracks.h), add those matches to the inlier tracks and refine and check once
  // more on the points three references agree on. Their pose is kept when the check
  // accepts it with more agreeing points than the inlier tracks' pose, or when that one
  // was rejected.
  bool tracks = true;
  // LT: match the query along the LT pose's epipolar lines in every reference and
  // estimate the pose again from the points three references agree on; that pose is kept
  // when the track check accepts it with more agreeing points than LT's own. Unset: where
  // the map's images are obfuscated, whose raw matches are few and ambiguous; on originals
  // LT's own matches are the more precise (docs/accuracy.md, "LT's tracks completed").
  std::optional<bool> lt_tracks;
  // Rounds of guided matching after the pose: the query is matched again along the
  // pose's lines in each reference and the pose estimated again.
  int rounds = 0;
  GuidedMatchingOptions matching;  // band around each line (reference px), ratio test
  void check() const;
};

struct RefinementOptions {
  PoseRefinement method = PoseRefinement::kNone;
  // Sampson threshold (px) for the centroid (and feature) matches the refinement uses.
  // Centroids move when a segment grows or shrinks, so it is looser than E5+1's.
  double max_error_px = 4.0;
  SegmentMatchingOptions segment_matching;
  void check() const;
};

struct LocalizeOptions {
  PoseSolver solver = PoseSolver::kE5p1ThenLt;
  int top_k = 10;  // references retrieved and matched
  RerankOptions rerank;
  MatchingOptions matching;
  // Inlier thresholds in query pixels. The defaults suit images of 1-2 megapixels.
  double max_epipolar_error_px = 2.0;      // E5+1 and re-ranking: Sampson error
  double max_reprojection_error_px = 4.0;  // LT and the track check: reprojection error
  TrackTriangulationOptions triangulation;
  // Fewer: "not localized". LT with guided.lt_tracks keeps a pose with fewer (but more than
  // chance explains, chance_inliers.h) when the completed tracks' pose passes the track check.
  int min_inliers = 12;
  // How E5+1's samples fix the scale of the query's translation (semi_generalized_pose.h).
  QueryScale e5p1_scale = QueryScale::kConsensus;
  // Seed and iterations of every pose RANSAC; each stage sets max_error to its threshold
  // (see stage_ransac), so ransac.max_error is not used.
  RansacOptions ransac;
  TrackCheckOptions track_check;
  GuidedOptions guided;
  RefinementOptions refinement;
  // Refine the final pose on its points and on the epipolar constraints of every other
  // match with the references it used (joint_refinement.h).
  bool joint_refinement = true;
  // Threads one query may use (references matched concurrently, extractions side by
  // side). The result is the same for any count.
  int threads = 1;

  // Throws obscura::Error naming the field path ("rerank.shortlist: expected ...").
  void check() const;
};

// References retrieved by global similarity: the re-ranking shortlist, or top_k.
int references_retrieved(const LocalizeOptions& options);

// options.ransac with the inlier threshold of one stage; min_iterations is capped at
// max_iterations, so a small --ransac-max-iterations alone is valid.
RansacOptions stage_ransac(const RansacOptions& ransac, double max_error);

}  // namespace obscura
