#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/guided_matching.h"
#include "obscura/map/map_database.h"
#include "obscura/localization/segment_matching.h"
#include "obscura/obfuscation/scheme.h"
#include "obscura/retrieval/reranking.h"

namespace obscura {

enum class PoseSolver {
  kE5p1,                // semi-generalized relative pose (E5+1) LO-RANSAC
  kLocalTriangulation,  // triangulate from the references, then P3P LO-RANSAC
};
PoseSolver parse_pose_solver(const std::string& name);  // "e5p1" | "lt"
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
PoseRefinement parse_pose_refinement(const std::string& name);  // "none" | "segments" | "segments+features"
std::string pose_refinement_name(PoseRefinement refinement);

struct LocalizeOptions {
  PoseSolver solver = PoseSolver::kE5p1;
  int top_k = 10;                 // references retrieved and matched
  // Second retrieval stage (retrieval/reranking.h): the first rerank_shortlist references
  // by global similarity (0: top_k) are matched with the query, verified by a two-view
  // relative pose (Sampson error within max_epipolar_error_px, rerank_min_inliers
  // inliers) and ordered by `rerank`; the first top_k are used. Nothing: the global
  // order. With the shortlist at top_k this reorders (for reports and evaluation) the
  // references the localizer matches anyway, for a few milliseconds of RANSAC each, and
  // leaves the pose as it is; a longer shortlist costs its extra matching.
  std::optional<RerankScore> rerank = RerankScore::kParallax;
  int rerank_shortlist = 0;
  int rerank_min_inliers = 15;
  int matches_per_pair = 1024;    // most confident matches kept per pair (the paper's 1024)
  int min_matches_per_reference = 8;  // references with fewer matches are not used
  // Inlier thresholds in query pixels. The defaults suit images of 1-2 megapixels.
  double max_epipolar_error_px = 2.0;       // E5+1: Sampson error
  double max_reprojection_error_px = 4.0;   // LT: reprojection error
  // LT: query points within this radius form one track (dense matches; sparse keypoints
  // are linked by identity), and the triangulation gates.
  double merge_radius_px = 5.0;
  double min_triangulation_angle_deg = 1.0;
  double max_triangulation_error_px = 4.0;
  int min_inliers = 12;           // fewer: "not localized"
  // E5+1 fixes the query's scale from epipolar geometry alone, which is weak when the
  // reference centres lie near a line through the query: a wrong pose can explain the
  // matches. Query keypoints matched in two references are triangulated from the
  // references' poses alone; fewer than e5p1_min_tracks such points, or fewer than this
  // share of them reprojecting into the query within max_reprojection_error_px, rejects
  // the pose. 0: no check.
  double e5p1_min_track_agreement = 0.5;
  int e5p1_min_tracks = 10;
  // E5+1: when at least e5p1_min_tracks such points exist, re-estimate the pose from them
  // by P3P LO-RANSAC (the E5+1 inliers filter the matches, the points fix the scale).
  bool e5p1_track_refinement = true;
  // E5+1: also match the query again along the E5+1 pose's epipolar lines in every
  // reference (guided_tracks.h), add those matches to the inlier tracks and refine and
  // check once more on the points three references agree on. Their pose is kept when the
  // check accepts it with more agreeing points than the inlier tracks' pose, or when that
  // one was rejected.
  bool e5p1_guided_tracks = true;
  // E5+1: when no pose survives (E5+1 failed, or the track check rejected every pose),
  // localize by local triangulation on all matches instead. Off by default: the pose is
  // then not E5+1's, and results report it ("fallback").
  bool e5p1_lt_fallback = false;
  // Rounds of guided matching: the pose found so far predicts each reference's epipolar
  // lines, the query is matched again along them and the pose estimated again.
  int guided_rounds = 0;
  double guided_max_epipolar_distance_px = 4.0;  // band around each line, reference pixels
  double guided_ratio = 0.9;                      // ratio test among the candidates on a line
  uint64_t seed = 0;
  int ransac_min_iterations = 100;  // samples drawn before the adaptive stop may end RANSAC
  int ransac_max_iterations = 10000;
  PoseRefinement refine = PoseRefinement::kNone;
  // Refinement: Sampson threshold (px) for the centroid (and feature) matches it uses.
  // Centroids move when a segment grows or shrinks, so it is looser than E5+1's.
  double refine_max_error_px = 4.0;
  SegmentMatchingOptions segment_matching;

  void check() const;
  nlohmann::json to_json() const;
  GuidedMatchingOptions guided_matching() const { return {guided_max_epipolar_distance_px, guided_ratio}; }
};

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
  // Inlier correspondences (query pixel, reference pixel), for reports.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> inlier_matches;
};

struct StageTimings {
  // rerank: the two-view verification of the matched shortlist (the shortlist's matching
  // is in match).
  double obfuscate_ms = 0, extract_ms = 0, retrieve_ms = 0, match_ms = 0, rerank_ms = 0, pose_ms = 0, total_ms = 0;
  nlohmann::json to_json() const;
};

struct LocalizationResult {
  bool localized = false;
  std::string reason;            // why not, when !localized
  Rigid3d cam_from_world;
  int num_inliers = 0;
  int num_points3D = 0;          // LT, and E5+1 with the track check: triangulated tracks
  int num_tracks_agreeing = 0;   // E5+1 with the track check: tracks the pose reprojects
  bool tracks_from_guided_matching = false;  // E5+1: the tracks were completed by guided matching
  std::string solver_fallback;   // E5+1 with e5p1_lt_fallback: "lt (e5p1: why it failed)" when LT gave the pose
  std::vector<ReferenceOutcome> references;
  // Every reference retrieved (and re-ranked), best first, before those with too few
  // matches were dropped from `references` (which lists the rest in the same order).
  std::vector<std::string> retrieved;
  StageTimings timings;
  cv::Mat obfuscated_query;      // the image the query was matched as
  // With a refinement: the pose before it (equal to cam_from_world when the refinement
  // found too little to work with), and what it used.
  std::optional<Rigid3d> unrefined_cam_from_world;
  nlohmann::json refinement;     // {"method", "centroid_matches", "centroid_inliers", "applied"[, "skipped"]}

  // {"localized", "reason", "pose": {"qvec", "tvec"}, "inliers", "references": [...], "timings_ms"[, "refinement"]}
  nlohmann::json to_json() const;
};

struct QueryInput {
  std::string name;
  cv::Mat image;                  // the original photo, or with already_obfuscated the obfuscated image
  bool already_obfuscated = false;
  Camera camera;
  // The query's global descriptor computed by the client (on its original photo);
  // without it the localizer computes one when it can.
  std::optional<Eigen::VectorXf> global_descriptor;
  std::string exclude_reference;  // left out of retrieval (leave-one-out evaluation)
  uint64_t seed = 0;              // for obfuscations with random colours
};

struct LocalizerSetup {
  std::filesystem::path models_dir;
  // Obfuscate queries with another scheme than the map's (the paper's asymmetric
  // setups, e.g. original queries against an obfuscated map). Empty: the map's scheme.
  std::optional<ObfuscationScheme> query_obfuscation;
};

// A loaded map ready to localize queries. localize() is const and safe to call from
// several threads at once.
class Localizer {
 public:
  Localizer(const std::filesystem::path& map_path, const LocalizerSetup& setup);
  ~Localizer();
  Localizer(const Localizer&) = delete;
  Localizer& operator=(const Localizer&) = delete;

  LocalizationResult localize(const QueryInput& query, const LocalizeOptions& options) const;

  const MapMetadata& metadata() const;
  const ObfuscationScheme& map_scheme() const;
  const ObfuscationScheme& query_scheme() const;
  size_t num_references() const;
  // The global descriptor of a query photo as the map's retrieval expects it (what a
  // client computes locally); nothing for maps that retrieve without descriptors.
  std::optional<Eigen::VectorXf> global_descriptor(const cv::Mat& original) const;
  // Obfuscates `image` with the query scheme (what a client sends).
  cv::Mat obfuscate_query(const cv::Mat& image, const std::string& name, uint64_t seed) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace obscura
