#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace obscura {

// Dot products of byte descriptors (whole numbers 0..255, as OpenCV's SIFT gives) in
// integer arithmetic, exact on every path. The instruction sets, slowest first:
//   kPortable:   plain int32 loops;
//   kAvx2:       bytes widened to 16 bits, _mm256_madd_epi16 (16 products per instruction);
//   kAvx512Vnni: vpdpbusd (64 byte products per instruction, summed in 32 bits).
// maddubs / vpdpbusd multiply an unsigned byte by a *signed* one, so the database bytes
// are stored as d - 128 and 128 * sum(q) is added back: q.d = q.(d - 128) + 128 sum(q).
// AVX2's maddubs would also add two such products in saturating 16 bits (2 * 255 * 128 >
// 32767), so AVX2 takes the widened madd path instead.
enum class ByteKernel {
  kPortable,
  kAvx2,
  kAvx512Vnni,
};
const char* byte_kernel_name(ByteKernel kernel);  // "portable", "avx2", "avx512-vnni"
bool byte_kernel_supported(ByteKernel kernel);    // by this CPU (and OS)
ByteKernel fastest_byte_kernel();

// Database rows laid out for one kernel: panels of rows, interleaved so that one vector
// load holds a few dimensions of every row of the panel. The portable kernel reads the
// rows themselves (borrowed, not copied).
class PackedByteDescriptors {
 public:
  // Throws when `kernel` is not supported by this CPU.
  PackedByteDescriptors(const uint8_t* rows, int count, int dim, ByteKernel kernel = fastest_byte_kernel());

  int count() const { return count_; }
  int dim() const { return dim_; }
  ByteKernel kernel() const { return kernel_; }

 private:
  friend void byte_dot_products(const uint8_t*, int, const PackedByteDescriptors&, float*, size_t);
  const uint8_t* rows_;
  int count_, dim_;
  ByteKernel kernel_;
  std::vector<uint8_t> panels_;
};

// out[i * out_stride + j] = queries_i . database_j for `count` query rows of
// database.dim() bytes, as floats: exact while dim * 255² < 2^24 (dim <= 258), so for
// SIFT's 128 the same values the float kernel computes on the same descriptors.
void byte_dot_products(const uint8_t* queries, int count, const PackedByteDescriptors& database, float* out,
                       size_t out_stride);

}  // namespace obscura
