#include "obscura/features/dot_products.h"

#include <algorithm>
#include <cstring>

#include <Eigen/Core>
#include <immintrin.h>

namespace obscura {
namespace {

constexpr int kPanelRows = 16;   // database rows per panel: two 8-float vectors
constexpr int kTileQueries = 6;  // 6 x 2 accumulators + 2 panel vectors + 1 broadcast fit 16 registers

bool has_avx2_fma() {
  static const bool supported = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return supported;
}

// Dot products of `Queries` consecutive query rows with the 16 rows of one panel, stored to
// the first `columns` (<= 16) entries of each output row.
template <int Queries>
[[gnu::target("avx2,fma"), gnu::always_inline]] inline void panel_tile(const float* queries, int dim,
                                                                       const float* panel, float* out,
                                                                       size_t out_stride, int columns) {
  __m256 sums[Queries][2];
  for (int q = 0; q < Queries; ++q) sums[q][0] = sums[q][1] = _mm256_setzero_ps();
  for (int k = 0; k < dim; ++k) {
    const __m256 low = _mm256_loadu_ps(panel + k * kPanelRows);
    const __m256 high = _mm256_loadu_ps(panel + k * kPanelRows + 8);
    for (int q = 0; q < Queries; ++q) {
      const __m256 value = _mm256_broadcast_ss(queries + static_cast<size_t>(q) * dim + k);
      sums[q][0] = _mm256_fmadd_ps(value, low, sums[q][0]);
      sums[q][1] = _mm256_fmadd_ps(value, high, sums[q][1]);
    }
  }
  for (int q = 0; q < Queries; ++q) {
    float* row = out + static_cast<size_t>(q) * out_stride;
    if (columns == kPanelRows) {
      _mm256_storeu_ps(row, sums[q][0]);
      _mm256_storeu_ps(row + 8, sums[q][1]);
    } else {
      alignas(32) float all[kPanelRows];
      _mm256_store_ps(all, sums[q][0]);
      _mm256_store_ps(all + 8, sums[q][1]);
      std::memcpy(row, all, sizeof(float) * columns);
    }
  }
}

[[gnu::target("avx2,fma")]] void dot_products_avx2(const float* queries, int count, const float* panels,
                                                   int database_count, int dim, float* out, size_t out_stride) {
  const int panel_count = (database_count + kPanelRows - 1) / kPanelRows;
  for (int p = 0; p < panel_count; ++p) {
    const float* panel = panels + static_cast<size_t>(p) * dim * kPanelRows;
    const int columns = std::min(kPanelRows, database_count - p * kPanelRows);
    float* out_panel = out + static_cast<size_t>(p) * kPanelRows;
    int q = 0;
    for (; q + kTileQueries <= count; q += kTileQueries) {
      panel_tile<kTileQueries>(queries + static_cast<size_t>(q) * dim, dim, panel, out_panel + q * out_stride,
                               out_stride, columns);
    }
    for (; q < count; ++q) {
      panel_tile<1>(queries + static_cast<size_t>(q) * dim, dim, panel, out_panel + q * out_stride, out_stride,
                    columns);
    }
  }
}

}  // namespace

PackedDescriptors::PackedDescriptors(const float* rows, int count, int dim, DotProductKernel kernel)
    : rows_(rows), count_(count), dim_(dim), simd_(kernel == DotProductKernel::kFastest && has_avx2_fma()) {
  if (!simd_) return;
  const int panel_count = (count + kPanelRows - 1) / kPanelRows;
  panels_.assign(static_cast<size_t>(panel_count) * dim * kPanelRows, 0.0f);
  for (int r = 0; r < count; ++r) {
    float* panel = panels_.data() + static_cast<size_t>(r / kPanelRows) * dim * kPanelRows + r % kPanelRows;
    const float* row = rows + static_cast<size_t>(r) * dim;
    for (int k = 0; k < dim; ++k) panel[static_cast<size_t>(k) * kPanelRows] = row[k];
  }
}

void dot_products(const float* queries, int count, const PackedDescriptors& database, float* out, size_t out_stride) {
  if (count == 0 || database.count_ == 0) return;
  if (database.simd_) {
    dot_products_avx2(queries, count, database.panels_.data(), database.count_, database.dim_, out, out_stride);
    return;
  }
  using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const Eigen::Map<const RowMatrix> q(queries, count, database.dim_);
  const Eigen::Map<const RowMatrix> db(database.rows_, database.count_, database.dim_);
  Eigen::Map<RowMatrix, 0, Eigen::OuterStride<>> result(out, count, database.count_,
                                                        Eigen::OuterStride<>(static_cast<Eigen::Index>(out_stride)));
  result.noalias() = q * db.transpose();
}

}  // namespace obscura
