// Brute-force neighbour search against a plain scan: the same two nearest (lowest index on
// ties) forward and backward, on descriptors with many exact ties, across block borders.

#include "obscura/features/nearest_neighbors.h"

#include <cmath>
#include <cstdio>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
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

// Both scans of the distance rows (the AVX2 one where the CPU has it, and the portable one),
// at database sizes with and without a partial last group of eight.
TEST(NeighborSearch, BruteForceEqualsAPlainScanWithTies) {
  Random random(21);
  for (const auto& [queries, database, dim, levels] :
       {std::tuple{300, 77, 4, 3}, std::tuple{513, 1000, 128, 256}, std::tuple{9, 2, 8, 2}, std::tuple{5, 1, 16, 4},
        std::tuple{70, 64, 3, 2}}) {
    const cv::Mat q = small_integers(random, queries, dim, levels);
    const cv::Mat db = small_integers(random, database, dim, levels);
    for (const bool vectorized : {true, false}) {
      NeighborSearchOptions options;
      options.vectorized_scan = vectorized;
      SCOPED_TRACE(vectorized ? "vectorized scan" : "portable scan");
      const NeighborSearchResult found = search_neighbors(q, db, DescriptorKind::kFloat, /*backward=*/true, options);
      expect_same(found.forward, reference_two_nearest(q, db), "forward");
      expect_same(found.backward, reference_two_nearest(db, q), "backward");
    }
  }
}

TEST(NeighborSearch, MissingNeighboursKeepIndexMinusOne) {
  Random random(2);
  const cv::Mat q = small_integers(random, 3, 8, 10), db = small_integers(random, 1, 8, 10);
  const NeighborSearchResult found = search_neighbors(q, db, DescriptorKind::kFloat, /*backward=*/false, NeighborSearchOptions{});
  ASSERT_EQ(found.forward.size(), 3u);
  for (const TwoNearest& entry : found.forward) {
    EXPECT_EQ(entry.best, 0);
    EXPECT_EQ(entry.second, -1);
    EXPECT_EQ(entry.second_distance, 0.0f);
  }
  EXPECT_TRUE(found.backward.empty());
}

// Byte descriptors take the integer kernels; every kernel the CPU has must find exactly
// the neighbours and distances of the float path on the same whole numbers, brute force
// and FLANN alike.
TEST(NeighborSearch, ByteDescriptorsFindWhatTheirFloatCopiesFind) {
  Random random(8);
  for (const auto& [queries, database, dim] : {std::tuple{513, 1000, 128}, std::tuple{50, 37, 7}}) {
    const cv::Mat q = small_integers(random, queries, dim, 256), db = small_integers(random, database, dim, 256);
    cv::Mat q_bytes, db_bytes;
    q.convertTo(q_bytes, CV_8U);
    db.convertTo(db_bytes, CV_8U);
    for (const NeighborSearch method : {NeighborSearch::kBruteForce, NeighborSearch::kFlann}) {
      NeighborSearchOptions options;
      options.method = method;
      const NeighborSearchResult expected = search_neighbors(q, db, DescriptorKind::kFloat, true, options);
      for (const ByteKernel kernel : {ByteKernel::kPortable, ByteKernel::kAvx2, ByteKernel::kAvx512Vnni}) {
        if (!byte_kernel_supported(kernel)) {
          std::printf("[  SKIPPED ] the %s kernel: this CPU lacks its instructions\n", byte_kernel_name(kernel));
          continue;
        }
        options.byte_kernel = kernel;
        const NeighborSearchResult found = search_neighbors(q_bytes, db_bytes, DescriptorKind::kUint8, true, options);
        for (const auto& [side, a, b] : {std::tuple{"forward", &found.forward, &expected.forward},
                                         std::tuple{"backward", &found.backward, &expected.backward}}) {
          ASSERT_EQ(a->size(), b->size());
          for (size_t i = 0; i < a->size(); ++i) {
            ASSERT_EQ((*a)[i].best, (*b)[i].best) << side << " " << i << " " << byte_kernel_name(kernel);
            ASSERT_EQ((*a)[i].second, (*b)[i].second) << side << " " << i;
            ASSERT_EQ((*a)[i].best_distance, (*b)[i].best_distance) << side << " " << i;  // bit for bit
            ASSERT_EQ((*a)[i].second_distance, (*b)[i].second_distance) << side << " " << i;
          }
        }
      }
    }
  }
  EXPECT_NE(testing::error_of([] { search_neighbors(cv::Mat(2, 4, CV_32F), cv::Mat(2, 4, CV_32F), DescriptorKind::kUint8,
                                           false, {}); }).find("uint8 descriptors to match must both be CV_8U"),
            std::string::npos);
}

}  // namespace
}  // namespace obscura
