#include "obscura/localization/imported_candidates.h"

#include <fmt/format.h>

#include "obscura/util/error.h"

namespace obscura {

Retrieved shortlisted_candidates(const LoadedMap& map, const QueryInput& query, const LocalizeOptions& options) {
  Retrieved retrieved;
  const size_t wanted = static_cast<size_t>(references_retrieved(options));
  for (const std::string& name : *query.shortlist) {
    const auto it = map.index_of.find(name);
    if (it == map.index_of.end() || name == query.exclude_reference) continue;
    Candidate candidate;
    candidate.reference = it->second;
    candidate.score = 1.0f / static_cast<float>(retrieved.candidates.size() + 1);  // the rank, as a score
    retrieved.candidates.push_back(std::move(candidate));
    if (retrieved.candidates.size() == wanted) break;
  }
  if (query.shortlist->empty()) {
    retrieved.reason = "no references are shortlisted for it (pairs file or imported retrieval)";
  } else if (retrieved.candidates.empty()) {
    retrieved.reason = fmt::format("none of the {} references shortlisted for it is in the map", query.shortlist->size());
  }
  return retrieved;
}

Features query_features(const LoadedMap& map, const QueryInput& query, const cv::Mat& obfuscated) {
  if (!query.features) {
    if (!map.extractor) {
      fail("query {}: the map's features were imported ({}); give the query's features from an hloc file of the same "
           "extractor",
           query.name, map.feature_signature);
    }
    return map.extractor->extract(obfuscated);
  }
  if (query.features->extractor != map.feature_signature) {
    fail("query {}: its features are {}, the map's {}; a query needs features of the map's kind", query.name,
         query.features->extractor.empty() ? "unnamed" : query.features->extractor, map.feature_signature);
  }
  query.features->check("query " + query.name);
  return *query.features;
}

void assign_imported_matches(const LoadedMap& map, const Features& query, const std::string& query_name,
                             const std::map<std::string, std::vector<Match>>& matches, int matches_per_pair,
                             std::vector<Candidate>* candidates) {
  for (size_t c = 0; c < candidates->size(); ++c) {
    Candidate& candidate = (*candidates)[c];
    candidate.retrieval_rank = static_cast<int>(c);
    const LoadedReference& reference = map.references[candidate.reference];
    const auto it = matches.find(reference.name);
    if (it == matches.end()) continue;
    check_matches(it->second, query.size(), reference.features.size(),
                  fmt::format("imported matches of query {} with {}", query_name, reference.name));
    candidate.matches = it->second;
    keep_most_confident(candidate.matches, matches_per_pair);
  }
}

}  // namespace obscura
