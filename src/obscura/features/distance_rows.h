#pragma once

#include <limits>

namespace obscura {

// Brute-force neighbour search, one row of a query block at a time: the row's squared
// Euclidean distances |q - d|² = |q|² + |d|² - 2 q.d from its dot products, its two
// nearest columns, and each column's two nearest rows so far. Strict comparisons in
// increasing index order keep the lowest index on ties.

// The two nearest of a distance sequence in lexicographic order (distance, then index):
// what a strict-comparison scan in index order keeps. Kept per SIMD lane and merged.
struct RowNearest {
  float best_distance = std::numeric_limits<float>::infinity();
  float second_distance = std::numeric_limits<float>::infinity();
  int best = -1;
  int second = -1;

  void offer(float distance, int index) {
    const bool before_best = distance < best_distance || (distance == best_distance && index < best);
    const bool before_second = distance < second_distance || (distance == second_distance && index < second);
    if (best < 0 || before_best) {
      second_distance = best_distance;
      second = best;
      best_distance = distance;
      best = index;
    } else if (second < 0 || before_second) {
      second_distance = distance;
      second = index;
    }
  }
};

// Each database column's two nearest query rows so far (structure of arrays, one entry
// per column); distances start at infinity and indices at -1.
struct ColumnNearest {
  float* best_distance;
  int* best;
  float* second_distance;
  int* second;
};

// Turns `values` (the dot products of query row `row` with every column) into squared
// distances (in place, or in registers), folds them into `columns` when given, and
// returns the row's two nearest columns. Rows must arrive in increasing order. With
// `vectorized` and AVX2, one fused pass does it; otherwise the portable loops (what a CPU
// without AVX2 runs, built for no particular instruction set) give the same result bit
// for bit.
RowNearest scan_distance_row(float* values, int columns, float query_norm, const float* database_norms, int row,
                             const ColumnNearest* column_nearest, bool vectorized);

}  // namespace obscura
