// Evaluation with features and matches imported from hloc files: when the files hold
// Obscura's own SIFT and matches, every pose is the native path's.

#include <gtest/gtest.h>

#include "obscura/eval/evaluation.h"
#include "obscura/features/feature_cache.h"
#include "obscura/features/hloc_h5.h"
#include "obscura/features/hloc_pairs.h"
#include "obscura/features/matcher.h"
#include "obscura/map/map_database.h"
#include "obscura/testing/scenes.h"
#include "obscura/testing/testing.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

TEST(ImportedEvaluation, ObscurasOwnSiftAndMatchesImportedGiveTheNativePoses) {
  OBSCURA_REQUIRE_DATA();
  const fs::path dir = testing::temp_dir("imported_evaluation");
  const std::vector<std::string> names = {"0003.jpg", "0004.jpg", "0005.jpg", "0006.jpg"};
  testing::write_model_subset(testing::fountain_dir() / "sparse", names, dir / "model");
  EvaluationOptions options;
  options.images_dir = testing::fountain_dir() / "images";
  options.model_dir = dir / "model";
  options.map_obfuscation.method = "original";
  options.features.params = Params::parse({"max_size=800"});
  options.retrieval.method = RetrievalMethod::kNone;  // every other reference is matched
  options.report_examples = 0;
  const EvaluationOutput native = run_evaluation(options, dir / "native");

  // Leave-one-out: each query's native features are its stored features as a reference.
  std::map<std::string, Features> features;
  MapDatabase map = MapDatabase::open(dir / "native" / "map.obscura");
  for (const MapReference& reference : map.read_references(/*with_images=*/false)) {
    features[reference.name] = deserialize_features(reference.features, reference.name);
  }
  write_hloc_features(dir / "feats-sift.h5", features);
  MatcherOptions matcher = MatcherOptions::for_extractor("sift");
  std::vector<HlocPairMatches> matches;
  std::vector<std::pair<std::string, std::string>> pairs;
  for (const auto& [query, query_features] : features) {
    for (const auto& [reference, reference_features] : features) {
      if (query == reference) continue;
      matches.push_back({query, reference, query_features.size(), match_features(query_features, reference_features, matcher)});
      pairs.emplace_back(query, reference);
    }
  }
  write_hloc_matches(dir / "matches.h5", matches);
  write_hloc_pairs(dir / "pairs.txt", pairs);

  options.features = FeatureConfig::parse("hloc:" + (dir / "feats-sift.h5").string(), {});
  options.imports.features = dir / "feats-sift.h5";
  options.imports.matches = dir / "matches.h5";
  options.imports.pairs = dir / "pairs.txt";
  const EvaluationOutput imported = run_evaluation(options, dir / "imported");

  ASSERT_EQ(imported.queries.size(), native.queries.size());
  int localized = 0;
  for (size_t i = 0; i < native.queries.size(); ++i) {
    const EvaluatedQuery& a = native.queries[i];
    const EvaluatedQuery& b = imported.queries[i];
    ASSERT_EQ(a.estimate.has_value(), b.estimate.has_value()) << a.outcome.name << ": " << a.reason << " / " << b.reason;
    if (!a.estimate) continue;
    ++localized;
    EXPECT_LT(center_distance(*a.estimate, *b.estimate), 1e-9) << a.outcome.name;
    EXPECT_LT(rotation_distance_deg(*a.estimate, *b.estimate), 1e-7) << a.outcome.name;
    EXPECT_EQ(a.details["inliers"], b.details["inliers"]) << a.outcome.name;
  }
  EXPECT_EQ(localized, 4);

  // The imported matches are what is matched: emptied for one pair, that reference is unusable.
  for (HlocPairMatches& pair : matches) {
    if (pair.name0 == "0005.jpg" && pair.name1 == "0004.jpg") pair.matches.clear();
  }
  write_hloc_matches(dir / "matches.h5", matches);
  const EvaluationOutput emptied = run_evaluation(options, dir / "emptied");
  for (const EvaluatedQuery& query : emptied.queries) {
    std::vector<std::string> used;
    for (const nlohmann::json& reference : query.details["references"]) used.push_back(reference["name"]);
    // (0004 itself is left out as a query.)
    const bool unmatched = query.outcome.name == "0005.jpg" || query.outcome.name == "0004.jpg";
    EXPECT_EQ(std::count(used.begin(), used.end(), "0004.jpg"), unmatched ? 0 : 1) << query.outcome.name;
  }
}

}  // namespace
}  // namespace obscura
