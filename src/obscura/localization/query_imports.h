#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "obscura/features/hloc_pairs.h"
#include "obscura/features/imported_features.h"
#include "obscura/localization/localize_options.h"
#include "obscura/localization/localizer.h"
#include "obscura/localization/query_input.h"
#include "obscura/retrieval/imported_retrieval.h"

namespace obscura {

// hloc files that replace stages of localization for the queries: `--features hloc:F`,
// `--matches M --pairs P`, `--retrieval hloc:G`. Empty paths: that stage runs as usual.
struct QueryImportFiles {
  std::filesystem::path features;            // the queries' local features
  std::filesystem::path matches;             // query-reference matches (needs features and pairs)
  std::filesystem::path pairs;               // each query's references, best first
  std::filesystem::path global_descriptors;  // retrieval by these instead of the map's

  bool empty() const { return features.empty() && matches.empty() && pairs.empty() && global_descriptors.empty(); }
  // Fails naming the option (--matches, --pairs, --retrieval) of a combination that
  // cannot work.
  void check() const;
};

// The imports opened once for a batch, checked against the map before any query.
class QueryImports {
 public:
  // Fails when a file cannot be read, or when the features' kind and the map's disagree
  // (a map of imported features needs the queries' from a file of the same kind, a map
  // of extracted features cannot take imported ones).
  QueryImports(const QueryImportFiles& files, const Localizer& localizer);

  // Fails naming the file when query `name` has no features in it (run for every query
  // before any work).
  void check_query(const std::string& name) const;

  // Sets query->features, shortlist and matches from the files. A pair the matches file
  // does not hold is left out of query->matches: that reference is not matched.
  void add_to(QueryInput* query, const LocalizeOptions& options) const;

 private:
  QueryImportFiles files_;
  std::optional<ImportedFeatures> features_;
  std::optional<HlocPairs> pairs_;
  std::optional<ImportedRetrieval> retrieval_;
  std::vector<std::string> references_;
};

}  // namespace obscura
