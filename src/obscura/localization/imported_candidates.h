#pragma once

#include <map>
#include <string>
#include <vector>

#include "obscura/features/features.h"
#include "obscura/localization/candidates.h"
#include "obscura/localization/localize_options.h"
#include "obscura/localization/query_input.h"
#include "obscura/map/loaded_map.h"

namespace obscura {

// The candidates of a query's own shortlist (QueryInput::shortlist), in its order: the
// first references_retrieved(options) that the map holds, the excluded reference left out.
Retrieved shortlisted_candidates(const LoadedMap& map, const QueryInput& query, const LocalizeOptions& options);

// The query's features for this map: its imported ones, checked against the map's
// signature, or the map's extractor run on `obfuscated`.
Features query_features(const LoadedMap& map, const QueryInput& query, const cv::Mat& obfuscated);

// Imported matches given to each candidate instead of descriptor matching (the most
// confident `matches_per_pair`); sets retrieval_rank. Fails naming the query and the
// reference when an index is outside either image's keypoints.
void assign_imported_matches(const LoadedMap& map, const Features& query, const std::string& query_name,
                             const std::map<std::string, std::vector<Match>>& matches, int matches_per_pair,
                             std::vector<Candidate>* candidates);

}  // namespace obscura
