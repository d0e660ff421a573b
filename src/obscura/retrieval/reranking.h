#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "obscura/geometry/camera.h"

namespace obscura {

// What orders the geometrically verified references.
enum class RerankScore {
  // Most verified inliers first: the reference that shares the most of the scene.
  kInliers,
  // Smallest median parallax of the verified inliers first. The angle between the two
  // rays of a matched point is about the baseline over the point's depth, and it needs
  // no scale, so among references that see the same surfaces it orders them by the
  // distance of their centre from the query's.
  kParallax,
};
// "inliers" | "parallax"; throws naming `field` otherwise.
RerankScore parse_rerank_score(const std::string& name, const std::string& field = "rerank.score");
std::string rerank_score_name(RerankScore score);

struct RerankingOptions {
  RerankScore score = RerankScore::kParallax;
  // Two-view verification: Sampson error threshold (query pixels; suits 1-2 megapixel
  // images, as the localizer's E5+1 threshold) and the inliers a reference needs to count
  // as verified.
  double max_epipolar_error_px = 2.0;
  int min_inliers = 15;
  int ransac_max_iterations = 1000;
  uint64_t seed = 0;  // candidate c is verified with seed + c
  int threads = 1;    // candidates verified at once; the result does not depend on it

  void check() const;
};

// One retrieved reference: its intrinsics, global similarity and matches with the query.
struct RerankCandidate {
  Camera camera;
  float retrieval_score = 0;
  std::vector<Eigen::Vector2d> query_points;      // pixels in the query
  std::vector<Eigen::Vector2d> reference_points;  // matching pixels in the reference
  std::vector<float> scores;                      // optional match confidences
};

struct RerankedCandidate {
  int candidate = -1;  // index into the candidates given
  bool verified = false;
  int num_inliers = 0;
  double median_parallax_deg = 0;  // of the inliers; 0 when not verified
};

// Second-stage retrieval: verifies each candidate by a two-view relative pose with known
// intrinsics (five-point LO-RANSAC, estimators/relative_pose.h) and returns all of them
// re-ordered: verified candidates first, ordered by `score`, then the others; ties and
// the unverified keep the retrieval order (higher retrieval_score first, then input order).
std::vector<RerankedCandidate> rerank_by_verification(const Camera& query_camera,
                                                      const std::vector<RerankCandidate>& candidates,
                                                      const RerankingOptions& options);

}  // namespace obscura
