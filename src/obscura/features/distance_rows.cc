#include "obscura/features/distance_rows.h"

#include <immintrin.h>

#include <algorithm>

namespace obscura {
namespace {

// One step of a strict scan in increasing index order over a (best, second) pair, written
// as selects so that loops of it vectorize.
[[gnu::always_inline]] inline void fold_nearer(float distance, int index, float& best_distance, int& best,
                                               float& second_distance, int& second) {
  const bool before_best = distance < best_distance;
  const bool before_second = distance < second_distance;
  second_distance = before_best ? best_distance : (before_second ? distance : second_distance);
  second = before_best ? best : (before_second ? index : second);
  best_distance = before_best ? distance : best_distance;
  best = before_best ? index : best;
}

// One row of squared distances |q - d|² = |q|² + |d|² - 2 q.d (clamped against rounding
// below zero) from its dot products, in place, while folding it into every column's two
// nearest rows (structure of arrays, so the loop is branch-free and vectorizes). `row` is
// the query's index; rows arrive in increasing order, so strict comparisons keep the
// lowest index on ties.
void distances_and_columns(float* __restrict values, int columns, float query_norm,
                           const float* __restrict database_norms, int row, bool update_columns,
                           float* __restrict best_distance, int* __restrict best, float* __restrict second_distance,
                           int* __restrict second) {
  for (int c = 0; c < columns; ++c) values[c] = std::max(0.0f, query_norm + database_norms[c] - 2 * values[c]);
  if (!update_columns) return;
  // After the first rows few values beat a column's second nearest: test a chunk first and
  // skip it (no stores) when none does.
  constexpr int kChunk = 16;
  const auto update = [&](int c) {
    fold_nearer(values[c], row, best_distance[c], best[c], second_distance[c], second[c]);
  };
  int c0 = 0;
  for (; c0 + kChunk <= columns; c0 += kChunk) {
    int any = 0;
    for (int c = c0; c < c0 + kChunk; ++c) any |= values[c] < second_distance[c];
    if (!any) continue;
    for (int c = c0; c < c0 + kChunk; ++c) update(c);
  }
  for (; c0 < columns; ++c0) update(c0);
}

// The two nearest columns of one row: eight interleaved scans, then merged.
RowNearest row_two_nearest(const float* __restrict values, int columns) {
  constexpr int kLanes = 8;
  float best_distance[kLanes], second_distance[kLanes];
  int best[kLanes], second[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    best_distance[l] = second_distance[l] = std::numeric_limits<float>::infinity();
    best[l] = second[l] = -1;
  }
  int c = 0;
  for (; c + kLanes <= columns; c += kLanes) {
    // Most chunks hold nothing nearer than the lanes' second nearest.
    int any = 0;
    for (int l = 0; l < kLanes; ++l) any |= values[c + l] < second_distance[l];
    if (!any) continue;
    for (int l = 0; l < kLanes; ++l) {
      fold_nearer(values[c + l], c + l, best_distance[l], best[l], second_distance[l], second[l]);
    }
  }
  RowNearest nearest;
  for (int l = 0; l < kLanes; ++l) {
    if (best[l] >= 0) nearest.offer(best_distance[l], best[l]);
    if (second[l] >= 0) nearest.offer(second_distance[l], second[l]);
  }
  for (; c < columns; ++c) nearest.offer(values[c], c);
  return nearest;
}

// distances_and_columns and row_two_nearest fused into one pass, the eight lanes of the
// row scan in one AVX2 register each: the same operations on the same values in the same
// order (no FMA), hence the same neighbours and distances bit for bit. One pass instead
// of three over the row is what makes it pay: the dot products themselves are the
// cheaper part of a brute-force search.
[[gnu::target("avx2")]] RowNearest scan_row_avx2(const float* __restrict values, int columns, float query_norm,
                                                  const float* __restrict database_norms, int row,
                                                  bool update_columns, float* __restrict column_best_distance,
                                                  int* __restrict column_best,
                                                  float* __restrict column_second_distance,
                                                  int* __restrict column_second) {
  const __m256 zero = _mm256_setzero_ps(), two = _mm256_set1_ps(2.0f), norm = _mm256_set1_ps(query_norm);
  const __m256 row_index = _mm256_castsi256_ps(_mm256_set1_epi32(row));
  __m256 best_distance = _mm256_set1_ps(std::numeric_limits<float>::infinity()), second_distance = best_distance;
  __m256 best = _mm256_castsi256_ps(_mm256_set1_epi32(-1)), second = best;
  __m256i index = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i eight = _mm256_set1_epi32(8);
  int c = 0;
  for (; c + 8 <= columns; c += 8, index = _mm256_add_epi32(index, eight)) {
    // max(d, 0) as std::max(0.0f, d): +0 for -0 and for NaN.
    const __m256 d = _mm256_max_ps(
        _mm256_sub_ps(_mm256_add_ps(norm, _mm256_loadu_ps(database_norms + c)), _mm256_mul_ps(two, _mm256_loadu_ps(values + c))),
        zero);
    const __m256 before_best = _mm256_cmp_ps(d, best_distance, _CMP_LT_OQ);
    const __m256 before_second = _mm256_cmp_ps(d, second_distance, _CMP_LT_OQ);
    const __m256 lane_index = _mm256_castsi256_ps(index);
    second_distance = _mm256_blendv_ps(_mm256_blendv_ps(second_distance, d, before_second), best_distance, before_best);
    second = _mm256_blendv_ps(_mm256_blendv_ps(second, lane_index, before_second), best, before_best);
    best_distance = _mm256_blendv_ps(best_distance, d, before_best);
    best = _mm256_blendv_ps(best, lane_index, before_best);
    if (!update_columns) continue;
    // After the first rows few values beat a column's second nearest: no stores then.
    const __m256 column_second_d = _mm256_loadu_ps(column_second_distance + c);
    const __m256 nearer = _mm256_cmp_ps(d, column_second_d, _CMP_LT_OQ);
    if (_mm256_movemask_ps(nearer) == 0) continue;
    const __m256 column_best_d = _mm256_loadu_ps(column_best_distance + c);
    const __m256 column_best_i = _mm256_loadu_ps(reinterpret_cast<const float*>(column_best + c));
    const __m256 column_second_i = _mm256_loadu_ps(reinterpret_cast<const float*>(column_second + c));
    const __m256 nearest = _mm256_cmp_ps(d, column_best_d, _CMP_LT_OQ);
    _mm256_storeu_ps(column_second_distance + c,
                     _mm256_blendv_ps(_mm256_blendv_ps(column_second_d, d, nearer), column_best_d, nearest));
    _mm256_storeu_ps(reinterpret_cast<float*>(column_second + c),
                     _mm256_blendv_ps(_mm256_blendv_ps(column_second_i, row_index, nearer), column_best_i, nearest));
    _mm256_storeu_ps(column_best_distance + c, _mm256_blendv_ps(column_best_d, d, nearest));
    _mm256_storeu_ps(reinterpret_cast<float*>(column_best + c), _mm256_blendv_ps(column_best_i, row_index, nearest));
  }
  alignas(32) float lane_best_distance[8], lane_second_distance[8];
  alignas(32) int lane_best[8], lane_second[8];
  _mm256_store_ps(lane_best_distance, best_distance);
  _mm256_store_ps(lane_second_distance, second_distance);
  _mm256_store_ps(reinterpret_cast<float*>(lane_best), best);
  _mm256_store_ps(reinterpret_cast<float*>(lane_second), second);
  RowNearest nearest;
  for (int l = 0; l < 8; ++l) {
    if (lane_best[l] >= 0) nearest.offer(lane_best_distance[l], lane_best[l]);
    if (lane_second[l] >= 0) nearest.offer(lane_second_distance[l], lane_second[l]);
  }
  for (; c < columns; ++c) {
    const float d = std::max(0.0f, query_norm + database_norms[c] - 2 * values[c]);
    if (update_columns) {
      fold_nearer(d, row, column_best_distance[c], column_best[c], column_second_distance[c], column_second[c]);
    }
    nearest.offer(d, c);
  }
  return nearest;
}

}  // namespace

RowNearest scan_distance_row(float* values, int columns, float query_norm, const float* database_norms, int row,
                             const ColumnNearest* column_nearest, bool vectorized) {
  static const bool has_avx2 = __builtin_cpu_supports("avx2");
  // Without columns to update, the column arrays are never touched.
  const bool update_columns = column_nearest != nullptr;
  const ColumnNearest none{nullptr, nullptr, nullptr, nullptr};
  const ColumnNearest& c = update_columns ? *column_nearest : none;
  if (vectorized && has_avx2) {
    return scan_row_avx2(values, columns, query_norm, database_norms, row, update_columns, c.best_distance, c.best,
                         c.second_distance, c.second);
  }
  distances_and_columns(values, columns, query_norm, database_norms, row, update_columns, c.best_distance, c.best,
                        c.second_distance, c.second);
  return row_two_nearest(values, columns);
}

}  // namespace obscura
