// One row scan against its definition: squared distances from dot products and norms, the
// row's two nearest and every column's two nearest rows, lowest index first on ties; the
// AVX2 pass (where the CPU has it) and the portable loops alike.

#include "obscura/features/distance_rows.h"

#include <algorithm>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "obscura/util/random.h"

namespace obscura {
namespace {

struct Nearest {
  float best_distance = std::numeric_limits<float>::infinity(), second_distance = best_distance;
  int best = -1, second = -1;
  void offer(float d, int index) {  // in increasing index order: strict comparisons
    if (d < best_distance) {
      second_distance = best_distance;
      second = best;
      best_distance = d;
      best = index;
    } else if (d < second_distance) {
      second_distance = d;
      second = index;
    }
  }
};

TEST(DistanceRows, ScanFindsTheTwoNearestOfEveryRowAndColumnWithTies) {
  Random random(5);
  for (const int columns : {1, 7, 8, 9, 64, 203}) {
    const int rows = 37;
    // Small whole numbers, so that many distances tie exactly.
    std::vector<float> dots(static_cast<size_t>(rows) * columns), query_norms(rows), database_norms(columns);
    for (float& v : dots) v = static_cast<float>(random.uniform_index(4));
    for (float& v : query_norms) v = static_cast<float>(8 + random.uniform_index(3));
    for (float& v : database_norms) v = static_cast<float>(8 + random.uniform_index(3));
    std::vector<Nearest> expected_rows(rows), expected_columns(columns);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < columns; ++c) {
        const float d = std::max(0.0f, query_norms[r] + database_norms[c] - 2 * dots[static_cast<size_t>(r) * columns + c]);
        expected_rows[r].offer(d, c);
        expected_columns[c].offer(d, r);
      }
    }
    for (const bool vectorized : {true, false}) {
      SCOPED_TRACE(testing::Message() << columns << " columns, " << (vectorized ? "vectorized" : "portable"));
      std::vector<float> values = dots, best_distance(columns, std::numeric_limits<float>::infinity()),
                         second_distance = best_distance;
      std::vector<int> best(columns, -1), second(columns, -1);
      const ColumnNearest column_nearest{best_distance.data(), best.data(), second_distance.data(), second.data()};
      for (int r = 0; r < rows; ++r) {
        const RowNearest found = scan_distance_row(values.data() + static_cast<size_t>(r) * columns, columns,
                                                   query_norms[r], database_norms.data(), r, &column_nearest, vectorized);
        ASSERT_EQ(found.best, expected_rows[r].best) << "row " << r;
        ASSERT_EQ(found.second, expected_rows[r].second) << "row " << r;
        ASSERT_EQ(found.best_distance, expected_rows[r].best_distance) << "row " << r;
        if (columns > 1) {
          ASSERT_EQ(found.second_distance, expected_rows[r].second_distance) << "row " << r;
        }
      }
      for (int c = 0; c < columns; ++c) {
        ASSERT_EQ(best[c], expected_columns[c].best) << "column " << c;
        ASSERT_EQ(second[c], expected_columns[c].second) << "column " << c;
        ASSERT_EQ(best_distance[c], expected_columns[c].best_distance) << "column " << c;
        ASSERT_EQ(second_distance[c], expected_columns[c].second_distance) << "column " << c;
      }
      // Without columns the row results are the same and no column array is needed.
      std::vector<float> again = dots;
      const RowNearest alone =
          scan_distance_row(again.data(), columns, query_norms[0], database_norms.data(), 0, nullptr, vectorized);
      EXPECT_EQ(alone.best, expected_rows[0].best);
      EXPECT_EQ(alone.second, expected_rows[0].second);
    }
  }
}

}  // namespace
}  // namespace obscura
