#include "obscura/features/byte_dot_products.h"

#include <algorithm>
#include <cstring>

#include <immintrin.h>

#include "obscura/util/error.h"

namespace obscura {
namespace {

// AVX2: panels of 16 rows; one 32-byte vector holds one pair of dimensions (as 16-bit
// values) of 8 rows, so _mm256_madd_epi16 against a broadcast query pair gives 8 sums.
constexpr int kAvx2PanelRows = 16;
constexpr int kAvx2TileQueries = 6;  // 6 x 2 accumulators + 2 panel vectors + 1 broadcast fit 16 registers
// AVX-512 VNNI: panels of 32 rows; one 64-byte vector holds four dimensions of 16 rows.
constexpr int kVnniPanelRows = 32;
constexpr int kVnniTileQueries = 8;  // 8 x 2 accumulators of 32 registers

int pairs_of(int dim) { return (dim + 1) / 2; }
int quads_of(int dim) { return (dim + 3) / 4; }

bool cpu_has_avx2() {
  static const bool supported = __builtin_cpu_supports("avx2");
  return supported;
}

bool cpu_has_avx512_vnni() {
  static const bool supported = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                                __builtin_cpu_supports("avx512vnni");
  return supported;
}

void portable_dot_products(const uint8_t* queries, int count, const uint8_t* rows, int database_count, int dim,
                           float* out, size_t out_stride) {
  for (int i = 0; i < count; ++i) {
    const uint8_t* q = queries + static_cast<size_t>(i) * dim;
    float* out_row = out + static_cast<size_t>(i) * out_stride;
    for (int j = 0; j < database_count; ++j) {
      const uint8_t* d = rows + static_cast<size_t>(j) * dim;
      int32_t sum = 0;
      for (int k = 0; k < dim; ++k) sum += static_cast<int32_t>(q[k]) * d[k];
      out_row[j] = static_cast<float>(sum);
    }
  }
}

// ---- AVX2 -------------------------------------------------------------------------------

// Each query's dimension pairs as 32-bit words (low half: even dimension), ready to broadcast.
std::vector<int32_t> widened_query_pairs(const uint8_t* queries, int count, int dim) {
  const int pairs = pairs_of(dim);
  std::vector<int32_t> widened(static_cast<size_t>(count) * pairs, 0);
  for (int i = 0; i < count; ++i) {
    const uint8_t* q = queries + static_cast<size_t>(i) * dim;
    for (int k = 0; k < dim; ++k) {
      widened[static_cast<size_t>(i) * pairs + k / 2] |= static_cast<int32_t>(q[k]) << (16 * (k % 2));
    }
  }
  return widened;
}

template <int Queries>
[[gnu::target("avx2"), gnu::always_inline]] inline void avx2_tile(const int32_t* query_pairs, int pairs,
                                                                  const int16_t* panel, float* out,
                                                                  size_t out_stride, int columns) {
  __m256i sums[Queries][2];
  for (int q = 0; q < Queries; ++q) sums[q][0] = sums[q][1] = _mm256_setzero_si256();
  for (int p = 0; p < pairs; ++p) {
    const __m256i low = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(panel + p * 2 * kAvx2PanelRows));
    const __m256i high = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(panel + p * 2 * kAvx2PanelRows + 16));
    for (int q = 0; q < Queries; ++q) {
      const __m256i pair = _mm256_set1_epi32(query_pairs[static_cast<size_t>(q) * pairs + p]);
      sums[q][0] = _mm256_add_epi32(sums[q][0], _mm256_madd_epi16(pair, low));
      sums[q][1] = _mm256_add_epi32(sums[q][1], _mm256_madd_epi16(pair, high));
    }
  }
  for (int q = 0; q < Queries; ++q) {
    float* row = out + static_cast<size_t>(q) * out_stride;
    const __m256 low = _mm256_cvtepi32_ps(sums[q][0]);
    const __m256 high = _mm256_cvtepi32_ps(sums[q][1]);
    if (columns == kAvx2PanelRows) {
      _mm256_storeu_ps(row, low);
      _mm256_storeu_ps(row + 8, high);
    } else {
      alignas(32) float all[kAvx2PanelRows];
      _mm256_store_ps(all, low);
      _mm256_store_ps(all + 8, high);
      std::memcpy(row, all, sizeof(float) * columns);
    }
  }
}

// Panel p, pair k, row r, half h at int16 index ((p * pairs + k) * 16 + r) * 2 + h.
std::vector<uint8_t> avx2_panels(const uint8_t* rows, int count, int dim) {
  const int pairs = pairs_of(dim);
  const int panel_count = (count + kAvx2PanelRows - 1) / kAvx2PanelRows;
  std::vector<uint8_t> bytes(static_cast<size_t>(panel_count) * pairs * kAvx2PanelRows * 2 * sizeof(int16_t), 0);
  int16_t* panels = reinterpret_cast<int16_t*>(bytes.data());
  for (int r = 0; r < count; ++r) {
    const size_t panel = static_cast<size_t>(r / kAvx2PanelRows) * pairs * kAvx2PanelRows * 2;
    for (int k = 0; k < dim; ++k) {
      panels[panel + (static_cast<size_t>(k / 2) * kAvx2PanelRows + r % kAvx2PanelRows) * 2 + k % 2] =
          rows[static_cast<size_t>(r) * dim + k];
    }
  }
  return bytes;
}

[[gnu::target("avx2")]] void avx2_dot_products(const uint8_t* queries, int count, const uint8_t* panel_bytes,
                                               int database_count, int dim, float* out, size_t out_stride) {
  const int pairs = pairs_of(dim);
  const std::vector<int32_t> query_pairs = widened_query_pairs(queries, count, dim);
  const int16_t* panels = reinterpret_cast<const int16_t*>(panel_bytes);
  const int panel_count = (database_count + kAvx2PanelRows - 1) / kAvx2PanelRows;
  for (int p = 0; p < panel_count; ++p) {
    const int16_t* panel = panels + static_cast<size_t>(p) * pairs * kAvx2PanelRows * 2;
    const int columns = std::min(kAvx2PanelRows, database_count - p * kAvx2PanelRows);
    float* out_panel = out + static_cast<size_t>(p) * kAvx2PanelRows;
    int q = 0;
    for (; q + kAvx2TileQueries <= count; q += kAvx2TileQueries) {
      avx2_tile<kAvx2TileQueries>(query_pairs.data() + static_cast<size_t>(q) * pairs, pairs, panel,
                                  out_panel + q * out_stride, out_stride, columns);
    }
    for (; q < count; ++q) {
      avx2_tile<1>(query_pairs.data() + static_cast<size_t>(q) * pairs, pairs, panel, out_panel + q * out_stride,
                   out_stride, columns);
    }
  }
}

// ---- AVX-512 VNNI ---------------------------------------------------------------------

// Panel p, quad k, row r, byte b at ((p * quads + k) * 32 + r) * 4 + b, holding d - 128
// as a signed byte (padding holds d = 0).
std::vector<uint8_t> vnni_panels(const uint8_t* rows, int count, int dim) {
  const int quads = quads_of(dim);
  const int panel_count = (count + kVnniPanelRows - 1) / kVnniPanelRows;
  std::vector<uint8_t> panels(static_cast<size_t>(panel_count) * quads * kVnniPanelRows * 4, 0x80);
  for (int r = 0; r < count; ++r) {
    const size_t panel = static_cast<size_t>(r / kVnniPanelRows) * quads * kVnniPanelRows * 4;
    for (int k = 0; k < dim; ++k) {
      panels[panel + (static_cast<size_t>(k / 4) * kVnniPanelRows + r % kVnniPanelRows) * 4 + k % 4] =
          rows[static_cast<size_t>(r) * dim + k] ^ 0x80;
    }
  }
  return panels;
}

template <int Queries>
[[gnu::target("avx512f,avx512bw,avx512vnni"), gnu::always_inline]] inline void vnni_tile(
    const uint8_t* queries, const int32_t* offsets, int quads, const uint8_t* panel, float* out, size_t out_stride,
    int columns) {
  __m512i sums[Queries][2];
  for (int q = 0; q < Queries; ++q) sums[q][0] = sums[q][1] = _mm512_set1_epi32(offsets[q]);
  for (int k = 0; k < quads; ++k) {
    const __m512i low = _mm512_loadu_si512(panel + static_cast<size_t>(k) * kVnniPanelRows * 4);
    const __m512i high = _mm512_loadu_si512(panel + static_cast<size_t>(k) * kVnniPanelRows * 4 + 64);
    for (int q = 0; q < Queries; ++q) {
      int32_t word;
      std::memcpy(&word, queries + (static_cast<size_t>(q) * quads + k) * 4, sizeof word);
      const __m512i quad = _mm512_set1_epi32(word);
      sums[q][0] = _mm512_dpbusd_epi32(sums[q][0], quad, low);
      sums[q][1] = _mm512_dpbusd_epi32(sums[q][1], quad, high);
    }
  }
  const __mmask16 low_mask = static_cast<__mmask16>(columns >= 16 ? 0xffff : (1u << columns) - 1);
  const __mmask16 high_mask = static_cast<__mmask16>(columns >= 32 ? 0xffff : columns <= 16 ? 0 : (1u << (columns - 16)) - 1);
  for (int q = 0; q < Queries; ++q) {
    float* row = out + static_cast<size_t>(q) * out_stride;
    _mm512_mask_storeu_ps(row, low_mask, _mm512_maskz_cvtepi32_ps(low_mask, sums[q][0]));
    _mm512_mask_storeu_ps(row + 16, high_mask, _mm512_maskz_cvtepi32_ps(high_mask, sums[q][1]));
  }
}

[[gnu::target("avx512f,avx512bw,avx512vnni")]] void vnni_dot_products(const uint8_t* queries, int count,
                                                                      const uint8_t* panels, int database_count,
                                                                      int dim, float* out, size_t out_stride) {
  // Query rows padded to whole quads, and the 128 * sum(q) that undoes the database's offset.
  const int quads = quads_of(dim);
  std::vector<uint8_t> padded(static_cast<size_t>(count) * quads * 4, 0);
  std::vector<int32_t> offsets(count, 0);
  for (int i = 0; i < count; ++i) {
    std::memcpy(&padded[static_cast<size_t>(i) * quads * 4], queries + static_cast<size_t>(i) * dim, dim);
    for (int k = 0; k < dim; ++k) offsets[i] += 128 * queries[static_cast<size_t>(i) * dim + k];
  }
  const int panel_count = (database_count + kVnniPanelRows - 1) / kVnniPanelRows;
  for (int p = 0; p < panel_count; ++p) {
    const uint8_t* panel = panels + static_cast<size_t>(p) * quads * kVnniPanelRows * 4;
    const int columns = std::min(kVnniPanelRows, database_count - p * kVnniPanelRows);
    float* out_panel = out + static_cast<size_t>(p) * kVnniPanelRows;
    int q = 0;
    for (; q + kVnniTileQueries <= count; q += kVnniTileQueries) {
      vnni_tile<kVnniTileQueries>(padded.data() + static_cast<size_t>(q) * quads * 4, offsets.data() + q, quads,
                                  panel, out_panel + q * out_stride, out_stride, columns);
    }
    for (; q < count; ++q) {
      vnni_tile<1>(padded.data() + static_cast<size_t>(q) * quads * 4, offsets.data() + q, quads, panel,
                   out_panel + q * out_stride, out_stride, columns);
    }
  }
}

}  // namespace

const char* byte_kernel_name(ByteKernel kernel) {
  switch (kernel) {
    case ByteKernel::kPortable: return "portable";
    case ByteKernel::kAvx2: return "avx2";
    case ByteKernel::kAvx512Vnni: return "avx512-vnni";
  }
  return "?";
}

bool byte_kernel_supported(ByteKernel kernel) {
  switch (kernel) {
    case ByteKernel::kPortable: return true;
    case ByteKernel::kAvx2: return cpu_has_avx2();
    case ByteKernel::kAvx512Vnni: return cpu_has_avx512_vnni();
  }
  return false;
}

ByteKernel fastest_byte_kernel() {
  if (cpu_has_avx512_vnni()) return ByteKernel::kAvx512Vnni;
  if (cpu_has_avx2()) return ByteKernel::kAvx2;
  return ByteKernel::kPortable;
}

PackedByteDescriptors::PackedByteDescriptors(const uint8_t* rows, int count, int dim, ByteKernel kernel)
    : rows_(rows), count_(count), dim_(dim), kernel_(kernel) {
  if (!byte_kernel_supported(kernel)) fail("the {} dot-product kernel needs a CPU this one is not", byte_kernel_name(kernel));
  if (kernel == ByteKernel::kAvx2) panels_ = avx2_panels(rows, count, dim);
  if (kernel == ByteKernel::kAvx512Vnni) panels_ = vnni_panels(rows, count, dim);
}

void byte_dot_products(const uint8_t* queries, int count, const PackedByteDescriptors& database, float* out,
                       size_t out_stride) {
  if (count == 0 || database.count_ == 0) return;
  switch (database.kernel_) {
    case ByteKernel::kPortable:
      portable_dot_products(queries, count, database.rows_, database.count_, database.dim_, out, out_stride);
      return;
    case ByteKernel::kAvx2:
      avx2_dot_products(queries, count, database.panels_.data(), database.count_, database.dim_, out, out_stride);
      return;
    case ByteKernel::kAvx512Vnni:
      vnni_dot_products(queries, count, database.panels_.data(), database.count_, database.dim_, out, out_stride);
      return;
  }
}

}  // namespace obscura
