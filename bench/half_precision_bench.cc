// Would float descriptors stored in half precision keep the same matches? XFeat on the ten
// neighbouring fountain-P11 pairs (0000-0001, ..., 0009-0010): the query's descriptors as
// extracted, the reference's as extracted and as a half-precision map would return them
// (serialize_features with FloatStorage::kFloat16). Counters: matches with float32
// references, and matches gained plus lost with half-precision ones (0: same matches).
//   build/obscura_bench --benchmark_filter=HalfPrecision
#include <algorithm>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>

#include "obscura/features/extractor.h"
#include "obscura/features/feature_cache.h"
#include "obscura/features/matcher.h"
#include "obscura/util/resources.h"

namespace obscura {
namespace {

std::set<std::pair<int, int>> match_set(const Features& query, const Features& reference,
                                        const MatcherOptions& options) {
  std::set<std::pair<int, int>> pairs;
  for (const Match& m : match_features(query, reference, options)) pairs.insert({m.query, m.reference});
  return pairs;
}

void BM_HalfPrecisionMatches(benchmark::State& state, const std::string& extractor_name) {
  std::vector<Features> features;
  try {
    const auto extractor = make_extractor(extractor_name, Params(), models_dir());
    for (int i = 0; i <= 10; ++i) {
      const cv::Mat photo = cv::imread(
          (data_dir() / "strecha" / "fountain-P11" / "images" / cv::format("%04d.jpg", i)).string(), cv::IMREAD_COLOR);
      if (photo.empty()) throw std::runtime_error("fountain-P11 images not found under " + data_dir().string());
      features.push_back(extractor->extract(photo));
    }
  } catch (const std::exception& error) {
    state.SkipWithError(error.what());
    return;
  }
  const MatcherOptions options = MatcherOptions::for_extractor(extractor_name);
  size_t matches = 0, differing = 0, pairs_differing = 0;
  for (auto _ : state) {
    matches = differing = pairs_differing = 0;
    for (size_t i = 0; i + 1 < features.size(); ++i) {
      const Features half = deserialize_features(
          serialize_features(features[i + 1], "bench", FloatStorage::kFloat16), "half-precision reference");
      const auto full_matches = match_set(features[i], features[i + 1], options);
      const auto half_matches = match_set(features[i], half, options);
      std::vector<std::pair<int, int>> changed;
      std::set_symmetric_difference(full_matches.begin(), full_matches.end(), half_matches.begin(),
                                    half_matches.end(), std::back_inserter(changed));
      matches += full_matches.size();
      differing += changed.size();
      pairs_differing += !changed.empty();
    }
  }
  state.counters["matches"] = static_cast<double>(matches);
  state.counters["differing"] = static_cast<double>(differing);
  state.counters["pairs_differing"] = static_cast<double>(pairs_differing);
}
BENCHMARK_CAPTURE(BM_HalfPrecisionMatches, xfeat, std::string("xfeat"))->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_HalfPrecisionMatches, rootsift, std::string("rootsift"))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace obscura
