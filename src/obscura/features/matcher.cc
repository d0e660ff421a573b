#include "obscura/features/matcher.h"

#include <algorithm>
#include <cmath>

#include "obscura/util/error.h"

namespace obscura {
namespace {

template <typename T>
float cosine_of_rows(const T* x, const T* y, int dim) {
  double dot = 0, nx = 0, ny = 0;
  for (int d = 0; d < dim; ++d) {
    dot += x[d] * y[d];  // float or int products, as the float path has always summed them
    nx += x[d] * x[d];
    ny += y[d] * y[d];
  }
  const double denominator = std::sqrt(nx * ny);
  return denominator > 0 ? static_cast<float>(dot / denominator) : 0.0f;
}

// Euclidean descriptors only (float or uint8).
float cosine_similarity(const cv::Mat& a, int i, const cv::Mat& b, int j) {
  if (a.type() == CV_8U) return cosine_of_rows(a.ptr<uint8_t>(i), b.ptr<uint8_t>(j), a.cols);
  return cosine_of_rows(a.ptr<float>(i), b.ptr<float>(j), a.cols);
}

}  // namespace

MatcherOptions MatcherOptions::for_extractor(const std::string& extractor) {
  MatcherOptions options;
  if (extractor == "xfeat") {
    options.ratio = 0.9;
    options.min_cosine = 0.82;
  }
  return options;
}

MatcherOptions MatcherOptions::from_params(const Params& params, const MatcherOptions& defaults) {
  MatcherOptions options = defaults;
  options.ratio = params.get_double("ratio", defaults.ratio);
  options.mutual = params.get_bool("mutual", defaults.mutual);
  options.min_cosine = params.get_double("min_cosine", defaults.min_cosine);
  options.max_hamming = params.get_int("max_hamming", defaults.max_hamming);
  options.top_n = params.get_int("top_n", defaults.top_n);
  options.search = params.get_choice("search", defaults.search, {"auto", "brute", "flann"});
  options.flann_min_size = params.get_int("flann_min_size", defaults.flann_min_size);
  options.neighbor.flann_checks = params.get_int("flann_checks", defaults.neighbor.flann_checks);
  options.neighbor.flann_trees = params.get_int("flann_trees", defaults.neighbor.flann_trees);
  options.neighbor.seed = static_cast<uint64_t>(params.get_int("seed", static_cast<int>(defaults.neighbor.seed)));
  options.check();
  return options;
}

void MatcherOptions::check() const {
  if (!(ratio > 0)) fail("ratio must be > 0 (>= 1: no ratio test), got {}", ratio);
  if (!(min_cosine >= -1 && min_cosine <= 1)) fail("min_cosine must be in [-1, 1], got {}", min_cosine);
  if (max_hamming < 0) fail("max_hamming must be >= 0 (0: off), got {}", max_hamming);
  if (top_n < 0) fail("top_n must be >= 0 (0: all), got {}", top_n);
  if (search != "auto" && search != "brute" && search != "flann") {
    fail("search must be auto, brute or flann, got '{}'", search);
  }
  if (flann_min_size < 1) fail("flann_min_size must be >= 1, got {}", flann_min_size);
  neighbor.check();
}

std::vector<Match> match_features(const Features& query, const Features& reference,
                                  const MatcherOptions& options) {
  options.check();
  query.check("query features");
  reference.check("reference features");
  if (!query.extractor.empty() && !reference.extractor.empty() &&
      query.extractor != reference.extractor) {
    fail("cannot match {} features against {} features", query.extractor, reference.extractor);
  }
  if (query.descriptor_kind != reference.descriptor_kind) {
    fail("cannot match {} descriptors against {} descriptors", descriptor_kind_name(query.descriptor_kind),
         descriptor_kind_name(reference.descriptor_kind));
  }
  std::vector<Match> matches;
  if (query.descriptors.empty() || reference.descriptors.empty()) return matches;

  NeighborSearchOptions search = options.neighbor;
  const bool use_flann =
      options.search == "flann" ||
      (options.search == "auto" && std::min(query.descriptors.rows, reference.descriptors.rows) >=
                                       options.flann_min_size);
  search.method = use_flann ? NeighborSearch::kFlann : NeighborSearch::kBruteForce;
  const NeighborSearchResult neighbors =
      search_neighbors(query.descriptors, reference.descriptors, query.descriptor_kind, options.mutual, search);

  const bool binary = query.binary();
  const bool ratio_test = options.ratio < 1;
  const float bits = static_cast<float>(query.descriptors.cols * 8);
  for (int i = 0; i < static_cast<int>(neighbors.forward.size()); ++i) {
    const TwoNearest& nn = neighbors.forward[i];
    if (nn.best < 0) continue;
    if (options.mutual && neighbors.backward[nn.best].best != i) continue;
    if (ratio_test && nn.second >= 0 && !(nn.best_distance < options.ratio * nn.second_distance)) {
      continue;
    }
    if (binary && options.max_hamming > 0 && nn.best_distance > options.max_hamming) continue;
    float confidence;
    if (ratio_test) {
      confidence = nn.second >= 0 && nn.second_distance > 0
                       ? 1.0f - nn.best_distance / nn.second_distance : 1.0f;
    } else if (binary) {
      confidence = 1.0f - nn.best_distance / bits;
    } else {
      confidence = cosine_similarity(query.descriptors, i, reference.descriptors, nn.best);
    }
    if (!binary && options.min_cosine > -1) {
      const float cosine = ratio_test
          ? cosine_similarity(query.descriptors, i, reference.descriptors, nn.best) : confidence;
      if (cosine < options.min_cosine) continue;
    }
    matches.push_back({i, nn.best, confidence});
  }
  keep_most_confident(matches, options.top_n);
  return matches;
}

}  // namespace obscura
