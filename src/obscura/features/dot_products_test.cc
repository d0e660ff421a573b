// The blocked dot-product kernel against a plain double-precision loop: exact on
// integer-valued descriptors (as OpenCV's SIFT gives), close on arbitrary floats, at sizes
// that leave partial tiles and panels.

#include "obscura/features/dot_products.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "obscura/util/random.h"

namespace obscura {
namespace {

std::vector<float> random_rows(Random& random, int count, int dim, bool integers) {
  std::vector<float> rows(static_cast<size_t>(count) * dim);
  for (float& value : rows) {
    value = integers ? static_cast<float>(random.uniform_index(256)) : static_cast<float>(random.normal());
  }
  return rows;
}

double reference_dot(const float* a, const float* b, int dim) {
  double sum = 0;
  for (int k = 0; k < dim; ++k) sum += static_cast<double>(a[k]) * b[k];
  return sum;
}

TEST(DotProducts, ExactOnIntegerDescriptorsAtAnySize) {
  Random random(11);
  for (const auto& [queries, database, dim] : {std::tuple{256, 300, 128}, std::tuple{7, 16, 128},
                                               std::tuple{13, 33, 64}, std::tuple{1, 1, 1}, std::tuple{5, 17, 3}}) {
    const std::vector<float> q = random_rows(random, queries, dim, true);
    const std::vector<float> db = random_rows(random, database, dim, true);
    for (const DotProductKernel kernel : {DotProductKernel::kFastest, DotProductKernel::kPortable}) {
      const PackedDescriptors packed(db.data(), database, dim, kernel);
      // A wider output than needed: the kernel must write exactly its columns.
      const size_t stride = static_cast<size_t>(database) + 5;
      std::vector<float> out(static_cast<size_t>(queries) * stride, -1.0f);
      dot_products(q.data(), queries, packed, out.data(), stride);
      for (int i = 0; i < queries; ++i) {
        for (int j = 0; j < database; ++j) {
          ASSERT_EQ(out[i * stride + j],
                    reference_dot(&q[static_cast<size_t>(i) * dim], &db[static_cast<size_t>(j) * dim], dim))
              << queries << "x" << database << "x" << dim << " at " << i << "," << j;
        }
        for (size_t j = database; j < stride; ++j) ASSERT_EQ(out[i * stride + j], -1.0f) << "wrote past its columns";
      }
    }
  }
}

TEST(DotProducts, CloseOnArbitraryFloats) {
  Random random(5);
  const int queries = 50, database = 70, dim = 64;
  const std::vector<float> q = random_rows(random, queries, dim, false);
  const std::vector<float> db = random_rows(random, database, dim, false);
  const PackedDescriptors packed(db.data(), database, dim);
  std::vector<float> out(static_cast<size_t>(queries) * database);
  dot_products(q.data(), queries, packed, out.data(), database);
  for (int i = 0; i < queries; ++i) {
    for (int j = 0; j < database; ++j) {
      EXPECT_NEAR(out[i * database + j],
                  reference_dot(&q[static_cast<size_t>(i) * dim], &db[static_cast<size_t>(j) * dim], dim), 1e-4);
    }
  }
}

}  // namespace
}  // namespace obscura
