#include "obscura/localization/query_imports.h"

#include "obscura/features/hloc_h5.h"
#include "obscura/util/error.h"

namespace obscura {

void QueryImportFiles::check() const {
  if (!matches.empty() && pairs.empty()) fail("--matches needs --pairs (the pairs the matches were computed for)");
  if (!matches.empty() && features.empty()) {
    fail("--matches needs --features hloc:FILE (the keypoints the matches index)");
  }
  if (!pairs.empty() && !global_descriptors.empty()) {
    fail("--pairs and --retrieval hloc:FILE both give the references to match; give one");
  }
}

QueryImports::QueryImports(const QueryImportFiles& files, const Localizer& localizer)
    : files_(files), references_(localizer.reference_image_names()) {
  files.check();
  const bool map_imports = localizer.feature_signature().rfind("hloc:", 0) == 0;
  if (!files.features.empty()) {
    features_.emplace(files.features);
    if (features_->signature() != localizer.feature_signature()) {
      fail("--features hloc:{}: these features are {}, the map's are {}; queries need features of the map's kind",
           files.features.string(), features_->signature(), localizer.feature_signature());
    }
  } else if (map_imports) {
    fail("the map's features were imported ({}); give the queries' with --features hloc:FILE",
         localizer.feature_signature());
  }
  if (!files.pairs.empty()) pairs_ = read_hloc_pairs(files.pairs);
  if (!files.global_descriptors.empty()) retrieval_.emplace(files.global_descriptors);
  if (!files.matches.empty() && !std::filesystem::is_regular_file(files.matches)) {
    fail("--matches {}: no such file", files.matches.string());
  }
}

void QueryImports::check_query(const std::string& name) const {
  if (features_ && !features_->has(name)) fail("{}: no features for query {}", files_.features.string(), name);
}

void QueryImports::add_to(QueryInput* query, const LocalizeOptions& options) const {
  if (features_) {
    query->features = features_->of(query->name, cv::Size(query->camera.width, query->camera.height));
  }
  if (pairs_) {
    const auto it = pairs_->find(query->name);
    query->shortlist = it == pairs_->end() ? std::vector<std::string>() : it->second;
  } else if (retrieval_) {
    std::vector<std::string> candidates;
    for (const std::string& name : references_) {
      if (name != query->exclude_reference) candidates.push_back(name);
    }
    query->shortlist = retrieval_->shortlist(query->name, candidates, references_retrieved(options));
  }
  if (!files_.matches.empty()) {
    std::map<std::string, std::vector<Match>> matches;
    for (const std::string& reference : *query->shortlist) {
      if (reference == query->exclude_reference) continue;
      std::optional<std::vector<Match>> found =
          find_hloc_matches(files_.matches, query->name, reference, query->features->size());
      if (found) matches[reference] = std::move(*found);
    }
    query->matches = std::move(matches);
  }
}

}  // namespace obscura
