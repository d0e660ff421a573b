#pragma once

#include <cstddef>
#include <vector>

namespace obscura {

// Database descriptors laid out for dot_products: panels of 16 rows, transposed so that one
// vector load holds one dimension of 16 rows, the last panel zero-padded. The rows are also
// kept (borrowed, not copied) for CPUs without AVX2 + FMA.
enum class DotProductKernel {
  kFastest,   // AVX2 + FMA where the CPU has them, else portable
  kPortable,  // Eigen's product
};

class PackedDescriptors {
 public:
  PackedDescriptors(const float* rows, int count, int dim, DotProductKernel kernel = DotProductKernel::kFastest);

  int count() const { return count_; }
  int dim() const { return dim_; }

 private:
  friend void dot_products(const float*, int, const PackedDescriptors&, float*, size_t);
  const float* rows_;
  int count_, dim_;
  bool simd_;
  std::vector<float> panels_;
};

// out[i * out_stride + j] = queries_i . database_j for `count` query rows of database.dim()
// floats. On CPUs with AVX2 and FMA a register-blocked kernel (6 queries x 16 database rows
// per step) runs about 3x faster than Eigen's generic product in this build; elsewhere
// Eigen computes it. Integer-valued descriptors (OpenCV's SIFT) whose products sum below
// 2^24 give exactly the same results on both paths.
void dot_products(const float* queries, int count, const PackedDescriptors& database, float* out, size_t out_stride);

}  // namespace obscura
