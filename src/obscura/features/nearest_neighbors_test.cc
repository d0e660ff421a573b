// Brute-force neighbour search against a plain scan: the same two nearest (lowest index on
// ties) forward and backward, on descriptors with many exact ties, across block borders.

#include "obscura/features/nearest_neighbors.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "obscura/util/random.h"

namespace obscura {
namespace {

// A strict scan in index order over exact squared distances.
std::vector<TwoNearest> reference_two_nearest(const cv::Mat& from, const cv::Mat& to) {
  std::vector<TwoNearest> result(from.rows);
  for (int i = 0; i < from.rows; ++i) {
    double best = 0, second = 0;
    TwoNearest& entry = result[i];
    for (int j = 0; j < to.rows; ++j) {
      const double d = cv::norm(from.row(i), to.row(j), cv::NORM_L2SQR);
      if (entry.best < 0 || d < best) {
        entry.second = entry.best;
        second = best;
        entry.best = j;
        best = d;
      } else if (entry.second < 0 || d < second) {
        entry.second = j;
        second = d;
      }
    }
    entry.best_distance = entry.best >= 0 ? static_cast<float>(std::sqrt(best)) : 0.0f;
    entry.second_distance = entry.second >= 0 ? static_cast<float>(std::sqrt(second)) : 0.0f;
  }
  return result;
}

void expect_same(const std::vector<TwoNearest>& found, const std::vector<TwoNearest>& expected, const char* side) {
  ASSERT_EQ(found.size(), expected.size()) << side;
  for (size_t i = 0; i < found.size(); ++i) {
    ASSERT_EQ(found[i].best, expected[i].best) << side << " " << i;
    ASSERT_EQ(found[i].second, expected[i].second) << side << " " << i;
    ASSERT_FLOAT_EQ(found[i].best_distance, expected[i].best_distance) << side << " " << i;
    ASSERT_FLOAT_EQ(found[i].second_distance, expected[i].second_distance) << side << " " << i;
  }
}

cv::Mat small_integers(Random& random, int rows, int dim, int levels) {
  cv::Mat descriptors(rows, dim, CV_32F);
  for (int r = 0; r < rows; ++r) {
    for (int k = 0; k < dim; ++k) descriptors.at<float>(r, k) = static_cast<float>(random.uniform_index(levels));
  }
  return descriptors;
}

TEST(NeighborSearch, BruteForceEqualsAPlainScanWithTies) {
  Random random(21);
  NeighborSearchOptions options;
  for (const auto& [queries, database, dim, levels] :
       {std::tuple{300, 77, 4, 3}, std::tuple{513, 1000, 128, 256}, std::tuple{9, 2, 8, 2}, std::tuple{5, 1, 16, 4}}) {
    const cv::Mat q = small_integers(random, queries, dim, levels);
    const cv::Mat db = small_integers(random, database, dim, levels);
    const NeighborSearchResult found = search_neighbors(q, db, /*backward=*/true, options);
    expect_same(found.forward, reference_two_nearest(q, db), "forward");
    expect_same(found.backward, reference_two_nearest(db, q), "backward");
  }
}

TEST(NeighborSearch, MissingNeighboursKeepIndexMinusOne) {
  Random random(2);
  const cv::Mat q = small_integers(random, 3, 8, 10), db = small_integers(random, 1, 8, 10);
  const NeighborSearchResult found = search_neighbors(q, db, /*backward=*/false, NeighborSearchOptions{});
  ASSERT_EQ(found.forward.size(), 3u);
  for (const TwoNearest& entry : found.forward) {
    EXPECT_EQ(entry.best, 0);
    EXPECT_EQ(entry.second, -1);
    EXPECT_EQ(entry.second_distance, 0.0f);
  }
  EXPECT_TRUE(found.backward.empty());
}

}  // namespace
}  // namespace obscura
