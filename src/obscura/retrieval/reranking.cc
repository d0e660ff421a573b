#include "obscura/retrieval/reranking.h"

#include <algorithm>

#include "obscura/estimators/relative_pose.h"
#include "obscura/util/error.h"
#include "obscura/util/parallel.h"

namespace obscura {

RerankScore parse_rerank_score(const std::string& name, const std::string& field) {
  if (name == "inliers") return RerankScore::kInliers;
  if (name == "parallax") return RerankScore::kParallax;
  fail("{}: expected parallax or inliers, got '{}'", field, name);
}

std::string rerank_score_name(RerankScore score) { return score == RerankScore::kInliers ? "inliers" : "parallax"; }

void RerankingOptions::check() const {
  if (!(max_epipolar_error_px > 0)) {
    fail("re-ranking max_epipolar_error_px: expected a positive threshold, got {}", max_epipolar_error_px);
  }
  if (min_inliers < 5) fail("re-ranking min_inliers: expected >= 5 (the five-point solver's sample), got {}", min_inliers);
  if (threads < 1) fail("re-ranking threads: expected >= 1, got {}", threads);
  if (ransac_max_iterations < 1) {
    fail("re-ranking ransac_max_iterations: expected at least 1, got {}", ransac_max_iterations);
  }
}

std::vector<RerankedCandidate> rerank_by_verification(const Camera& query_camera,
                                                      const std::vector<RerankCandidate>& candidates,
                                                      const RerankingOptions& options) {
  options.check();
  RelativePoseOptions pose_options;
  pose_options.ransac.max_error = options.max_epipolar_error_px;
  pose_options.ransac.max_iterations = options.ransac_max_iterations;
  pose_options.ransac.min_iterations = std::min(pose_options.ransac.min_iterations, options.ransac_max_iterations);
  pose_options.min_inliers = options.min_inliers;

  std::vector<RerankedCandidate> reranked(candidates.size());
  parallel_for(candidates.size(), options.threads, [&](size_t c) {
    const RerankCandidate& candidate = candidates[c];
    RerankedCandidate& outcome = reranked[c];
    outcome.candidate = static_cast<int>(c);
    RelativePoseOptions candidate_options = pose_options;
    candidate_options.ransac.seed = options.seed + c;
    const RelativePoseEstimate estimate = estimate_relative_pose(query_camera, candidate.query_points, candidate.camera,
                                                                 candidate.reference_points, candidate_options,
                                                                 candidate.scores);
    outcome.num_inliers = estimate.num_inliers;
    outcome.verified = estimate.success;
    if (!estimate.success) return;
    std::vector<double> parallax = estimate.inlier_parallax_deg;
    const auto middle = parallax.begin() + parallax.size() / 2;
    std::nth_element(parallax.begin(), middle, parallax.end());
    outcome.median_parallax_deg = *middle;
  });

  const auto by_retrieval = [&](const RerankedCandidate& a, const RerankedCandidate& b) {
    return candidates[a.candidate].retrieval_score > candidates[b.candidate].retrieval_score;
  };
  std::stable_sort(reranked.begin(), reranked.end(), [&](const RerankedCandidate& a, const RerankedCandidate& b) {
    if (a.verified != b.verified) return a.verified;
    if (a.verified) {
      if (options.score == RerankScore::kInliers && a.num_inliers != b.num_inliers) return a.num_inliers > b.num_inliers;
      if (options.score == RerankScore::kParallax && a.median_parallax_deg != b.median_parallax_deg) {
        return a.median_parallax_deg < b.median_parallax_deg;
      }
    }
    return by_retrieval(a, b);
  });
  return reranked;
}

}  // namespace obscura
