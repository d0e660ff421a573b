#include "obscura/sfm/image_pairs.h"

#include <algorithm>
#include <numeric>
#include <set>

#include "obscura/retrieval/vlad.h"
#include "obscura/util/error.h"

namespace obscura {

void ImagePairOptions::check() const {
  if (exhaustive_max_images < 2) fail("--obscura-exhaustive-max-images: expected >= 2, got {}", exhaustive_max_images);
  if (neighbors < 1) fail("--obscura-pairs-per-image: expected >= 1, got {}", neighbors);
}

std::vector<std::pair<int, int>> all_image_pairs(int count) {
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < count; ++i) {
    for (int j = i + 1; j < count; ++j) pairs.emplace_back(i, j);
  }
  return pairs;
}

std::vector<std::pair<int, int>> retrieval_image_pairs(const std::vector<Features>& features, int neighbors,
                                                       uint64_t seed) {
  if (neighbors < 1) fail("retrieval pairs: expected at least 1 neighbour, got {}", neighbors);
  std::vector<const Features*> pointers;
  for (const Features& f : features) pointers.push_back(&f);
  VladOptions options;
  options.kmeans.seed = seed;
  const VladVocabulary vocabulary = train_vlad(pointers, options);
  const int count = static_cast<int>(features.size());
  RowMatrixXf vectors(count, vocabulary.dimension());
  for (int i = 0; i < count; ++i) vectors.row(i) = vlad_encode(vocabulary, features[i]).transpose();
  const RowMatrixXf similarity = vectors * vectors.transpose();

  std::set<std::pair<int, int>> pairs;
  std::vector<int> order(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    std::iota(order.begin(), order.end(), 0);
    // Ties go to the lower index, so the shortlist is deterministic.
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return similarity(i, a) > similarity(i, b); });
    int taken = 0;
    for (const int j : order) {
      if (taken == neighbors) break;
      if (j == i) continue;
      pairs.emplace(std::min(i, j), std::max(i, j));
      ++taken;
    }
  }
  return {pairs.begin(), pairs.end()};
}

}  // namespace obscura
