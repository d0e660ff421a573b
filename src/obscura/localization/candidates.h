#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "obscura/features/features.h"
#include "obscura/localization/localize_options.h"
#include "obscura/localization/query_input.h"
#include "obscura/map/loaded_map.h"
#include "obscura/retrieval/reranking.h"

namespace obscura {

// A retrieved reference and its matches with the query.
struct Candidate {
  int reference = 0;  // position in LoadedMap::references
  float score = 0;
  std::vector<Match> matches;
  int retrieval_rank = 0;          // position in the global retrieval order
  RerankedCandidate verification;  // with re-ranking
};

struct Retrieved {
  std::vector<Candidate> candidates;  // best first
  std::string reason;                 // why none, when empty
};

// The query's global descriptor: the client's, or one computed here when the map's
// retrieval source allows (the obfuscated image, or the original photo when the query
// came unobfuscated); nothing for maps without retrieval.
std::optional<Eigen::VectorXf> query_descriptor(const LoadedMap& map, const QueryInput& query,
                                                const cv::Mat& obfuscated);

// The references_retrieved(options) nearest the query by its global descriptor, or every
// reference when there is none, the map has no retrieval and no more references than that.
Retrieved retrieve_candidates(const LoadedMap& map, const QueryInput& query,
                              const std::optional<Eigen::VectorXf>& descriptor, const LocalizeOptions& options);

// Matches the query's features with each candidate's reference, `threads` references at
// once; sets retrieval_rank.
void match_candidates(const LoadedMap& map, const Features& query, int matches_per_pair, int threads,
                      std::vector<Candidate>* candidates);

// With options.rerank.score: verifies the matched candidates and keeps the best top_k in
// that order; without: the first top_k.
std::vector<Candidate> rerank_candidates(const LoadedMap& map, const Camera& query_camera, const Features& query,
                                         const LocalizeOptions& options, std::vector<Candidate> candidates);

// The candidates' reference names, in their order.
std::vector<std::string> reference_names(const LoadedMap& map, const std::vector<Candidate>& candidates);

// The pose estimators take the references as a set, but their random sampling follows
// the input order; in the global retrieval order, re-ranking changes a pose only through
// the references it keeps.
void sort_by_retrieval_rank(std::vector<Candidate>* candidates);

// The candidates matched again along the epipolar lines `query_from_world` predicts.
std::vector<Candidate> guided_candidates(const LoadedMap& map, const Camera& query_camera, const Features& query,
                                         const Rigid3d& query_from_world, const LocalizeOptions& options,
                                         std::vector<Candidate> candidates);

// The candidates with at least matching.min_matches_per_reference matches.
std::vector<Candidate> usable_candidates(const std::vector<Candidate>& candidates, const MatchingOptions& matching);

// The pixels of each match in the query and the reference, and its confidence, appended to
// a solver's input (ReferenceView, RerankCandidate).
template <typename Correspondences>
void add_matched_pixels(const std::vector<Match>& matches, const Features& query, const Features& reference,
                        Correspondences* out) {
  for (const Match& match : matches) {
    const Keypoint& q = query.keypoints[match.query];
    const Keypoint& r = reference.keypoints[match.reference];
    out->query_points.emplace_back(q.x, q.y);
    out->reference_points.emplace_back(r.x, r.y);
    out->scores.push_back(match.confidence);
  }
}

}  // namespace obscura
