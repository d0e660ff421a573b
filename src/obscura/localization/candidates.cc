#include "obscura/localization/candidates.h"

#include <algorithm>

#include <fmt/format.h>

#include "obscura/features/matcher.h"
#include "obscura/localization/guided_matching.h"
#include "obscura/util/parallel.h"

namespace obscura {
namespace {

Candidate retrieved_candidate(int reference, float score) {
  Candidate candidate;
  candidate.reference = reference;
  candidate.score = score;
  return candidate;
}

}  // namespace

std::optional<Eigen::VectorXf> query_descriptor(const LoadedMap& map, const QueryInput& query,
                                                const cv::Mat& obfuscated) {
  if (query.global_descriptor || !map.index) return query.global_descriptor;
  if (map.retrieval.source == RetrievalSource::kObfuscated) return map.describe(obfuscated);
  if (!query.already_obfuscated) return map.describe(query.image);
  return std::nullopt;
}

Retrieved retrieve_candidates(const LoadedMap& map, const QueryInput& query,
                              const std::optional<Eigen::VectorXf>& descriptor, const LocalizeOptions& options) {
  Retrieved retrieved;
  const int available =
      static_cast<int>(map.references.size()) - (map.index_of.count(query.exclude_reference) ? 1 : 0);
  const int wanted = references_retrieved(options);
  if (!descriptor || !map.index) {
    if (available > wanted) {
      retrieved.reason = map.index
                             ? "retrieval needs the query's global descriptor (this map computes them on original images)"
                             : "the map has no retrieval and more references than top-k (or the re-ranking shortlist)";
      return retrieved;
    }
    for (size_t i = 0; i < map.references.size(); ++i) {
      if (map.references[i].name != query.exclude_reference) {
        retrieved.candidates.push_back(retrieved_candidate(static_cast<int>(i), 0.0f));
      }
    }
    return retrieved;
  }
  const GlobalDescriptorSet& descriptors = map.index->descriptors();
  if (descriptor->size() != descriptors.dimension()) {
    retrieved.reason = fmt::format("global descriptor has {} dimensions, the map's have {}", descriptor->size(),
                                   descriptors.dimension());
    return retrieved;
  }
  for (const RetrievalHit& hit : map.index->search(*descriptor, wanted, descriptors.method, query.exclude_reference)) {
    const auto it = map.index_of.find(descriptors.names[hit.index]);
    if (it != map.index_of.end()) retrieved.candidates.push_back(retrieved_candidate(it->second, hit.score));
  }
  return retrieved;
}

void match_candidates(const LoadedMap& map, const Features& query, int matches_per_pair, int threads,
                      std::vector<Candidate>* candidates) {
  MatcherOptions matcher = map.matcher;
  matcher.top_n = matches_per_pair;
  parallel_for(candidates->size(), threads, [&](size_t c) {
    Candidate& candidate = (*candidates)[c];
    candidate.retrieval_rank = static_cast<int>(c);
    candidate.matches = match_features(query, map.references[candidate.reference].features, matcher);
  });
}

std::vector<Candidate> rerank_candidates(const LoadedMap& map, const Camera& query_camera, const Features& query,
                                         const LocalizeOptions& options, std::vector<Candidate> candidates) {
  if (!options.rerank.score) {
    if (static_cast<int>(candidates.size()) > options.top_k) candidates.resize(options.top_k);
    return candidates;
  }
  RerankingOptions rerank_options;
  rerank_options.score = *options.rerank.score;
  rerank_options.max_epipolar_error_px = options.max_epipolar_error_px;
  rerank_options.min_inliers = options.rerank.min_inliers;
  rerank_options.seed = options.ransac.seed;
  rerank_options.threads = options.threads;
  std::vector<RerankCandidate> inputs;
  for (const Candidate& candidate : candidates) {
    const LoadedReference& reference = map.references[candidate.reference];
    RerankCandidate input;
    input.camera = reference.camera;
    input.retrieval_score = candidate.score;
    add_matched_pixels(candidate.matches, query, reference.features, &input);
    inputs.push_back(std::move(input));
  }
  std::vector<Candidate> reranked;
  for (const RerankedCandidate& verification : rerank_by_verification(query_camera, inputs, rerank_options)) {
    if (static_cast<int>(reranked.size()) == options.top_k) break;
    reranked.push_back(std::move(candidates[verification.candidate]));
    reranked.back().verification = verification;
  }
  return reranked;
}

std::vector<std::string> reference_names(const LoadedMap& map, const std::vector<Candidate>& candidates) {
  std::vector<std::string> names;
  for (const Candidate& candidate : candidates) names.push_back(map.references[candidate.reference].name);
  return names;
}

void sort_by_retrieval_rank(std::vector<Candidate>* candidates) {
  std::sort(candidates->begin(), candidates->end(),
            [](const Candidate& a, const Candidate& b) { return a.retrieval_rank < b.retrieval_rank; });
}

std::vector<Candidate> guided_candidates(const LoadedMap& map, const Camera& query_camera, const Features& query,
                                         const Rigid3d& query_from_world, const LocalizeOptions& options,
                                         std::vector<Candidate> candidates) {
  parallel_for(candidates.size(), options.threads, [&](size_t c) {
    Candidate& candidate = candidates[c];
    const LoadedReference& reference = map.references[candidate.reference];
    candidate.matches = match_along_epipolar_lines(query, query_camera, query_from_world, reference.features,
                                                   reference.camera, reference.cam_from_world,
                                                   options.guided.matching);
    keep_most_confident(candidate.matches, options.matching.matches_per_pair);
  });
  return candidates;
}

std::vector<Candidate> usable_candidates(const std::vector<Candidate>& candidates, const MatchingOptions& matching) {
  std::vector<Candidate> usable;
  for (const Candidate& candidate : candidates) {
    if (static_cast<int>(candidate.matches.size()) >= matching.min_matches_per_reference) usable.push_back(candidate);
  }
  return usable;
}

}  // namespace obscura
