// The integer dot-product kernels: the portable one against a plain 64-bit loop, every
// other one the CPU has against the portable one, bit for bit, on random bytes (the full
// 0..255 range, where maddubs-style 16-bit sums would saturate) and on fountain-P11's
// SIFT, at sizes that leave partial tiles and panels. Kernels the CPU lacks are skipped
// with a message.

#include "obscura/features/byte_dot_products.h"

#include <cstdio>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "obscura/features/dot_products.h"
#include "obscura/features/extractor.h"
#include "obscura/io/image_codec.h"
#include "obscura/testing/scenes.h"
#include "obscura/testing/testing.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

constexpr ByteKernel kAllKernels[] = {ByteKernel::kPortable, ByteKernel::kAvx2, ByteKernel::kAvx512Vnni};

std::vector<uint8_t> random_bytes(Random& random, int count, int dim, bool extremes) {
  std::vector<uint8_t> rows(static_cast<size_t>(count) * dim);
  for (uint8_t& value : rows) {
    value = extremes && random.uniform() < 0.5 ? 255 : static_cast<uint8_t>(random.uniform_index(256));
  }
  return rows;
}

// Dot products of every query with every database row, by `kernel`, into a wider output
// than needed (sentinel -1 past the columns).
std::vector<float> products(const std::vector<uint8_t>& queries, int count, const std::vector<uint8_t>& database,
                            int database_count, int dim, ByteKernel kernel, size_t stride) {
  const PackedByteDescriptors packed(database.data(), database_count, dim, kernel);
  std::vector<float> out(static_cast<size_t>(count) * stride, -1.0f);
  byte_dot_products(queries.data(), count, packed, out.data(), stride);
  return out;
}

bool skip_unsupported(ByteKernel kernel) {
  if (byte_kernel_supported(kernel)) return false;
  std::printf("[  SKIPPED ] the %s kernel: this CPU lacks its instructions\n", byte_kernel_name(kernel));
  return true;
}

TEST(ByteDotProducts, PortableKernelIsExact) {
  Random random(3);
  const int queries = 9, database = 21, dim = 128;
  const std::vector<uint8_t> q = random_bytes(random, queries, dim, true);
  const std::vector<uint8_t> db = random_bytes(random, database, dim, true);
  const std::vector<float> out = products(q, queries, db, database, dim, ByteKernel::kPortable, database);
  for (int i = 0; i < queries; ++i) {
    for (int j = 0; j < database; ++j) {
      int64_t sum = 0;
      for (int k = 0; k < dim; ++k) sum += int64_t{q[static_cast<size_t>(i) * dim + k]} * db[static_cast<size_t>(j) * dim + k];
      ASSERT_EQ(out[static_cast<size_t>(i) * database + j], static_cast<float>(sum)) << i << "," << j;
    }
  }
}

TEST(ByteDotProducts, EveryKernelEqualsThePortableOneOnRandomBytes) {
  Random random(17);
  for (const auto& [queries, database, dim] : {std::tuple{100, 300, 128}, std::tuple{7, 16, 128},
                                               std::tuple{13, 33, 64}, std::tuple{1, 1, 1}, std::tuple{9, 65, 3},
                                               std::tuple{17, 31, 130}}) {
    for (const bool extremes : {false, true}) {
      const std::vector<uint8_t> q = random_bytes(random, queries, dim, extremes);
      const std::vector<uint8_t> db = random_bytes(random, database, dim, extremes);
      const size_t stride = static_cast<size_t>(database) + 5;  // a kernel must write exactly its columns
      const std::vector<float> expected = products(q, queries, db, database, dim, ByteKernel::kPortable, stride);
      for (const ByteKernel kernel : kAllKernels) {
        if (skip_unsupported(kernel)) continue;
        EXPECT_EQ(products(q, queries, db, database, dim, kernel, stride), expected)
            << byte_kernel_name(kernel) << " " << queries << "x" << database << "x" << dim;
      }
    }
  }
}

// Real SIFT: the byte kernels give exactly the float kernel's dot products on the same
// descriptors, hence the same distances and neighbours.
TEST(ByteDotProducts, EveryKernelEqualsTheFloatKernelOnSift) {
  OBSCURA_REQUIRE_DATA();
  const auto sift = make_extractor("sift", Params(), "");
  const Features a = sift->extract(read_image(testing::fountain_dir() / "images/0004.jpg"));
  const Features b = sift->extract(read_image(testing::fountain_dir() / "images/0005.jpg"));
  ASSERT_EQ(a.descriptor_kind, DescriptorKind::kUint8);
  ASSERT_GT(a.size(), 1000u);
  const int queries = 500, database = b.descriptors.rows, dim = 128;  // 500 queries keep the test quick
  cv::Mat a_float, b_float;
  a.descriptors.rowRange(0, queries).convertTo(a_float, CV_32F);
  b.descriptors.convertTo(b_float, CV_32F);
  const PackedDescriptors packed_float(b_float.ptr<float>(), database, dim);
  std::vector<float> expected(static_cast<size_t>(queries) * database);
  dot_products(a_float.ptr<float>(), queries, packed_float, expected.data(), database);

  const std::vector<uint8_t> q(a.descriptors.data, a.descriptors.data + static_cast<size_t>(queries) * dim);
  const std::vector<uint8_t> db(b.descriptors.data, b.descriptors.data + static_cast<size_t>(database) * dim);
  for (const ByteKernel kernel : kAllKernels) {
    if (skip_unsupported(kernel)) continue;
    EXPECT_EQ(products(q, queries, db, database, dim, kernel, database), expected) << byte_kernel_name(kernel);
  }
}

// OpenCV's SIFT holds whole numbers 0..255 even as floats; the extractor stores them as
// bytes through to_whole_bytes, which refuses anything else, so the bytes are lossless.
TEST(ByteDotProducts, WholeBytesRefuseWhatIsNotAByte) {
  const cv::Mat whole = (cv::Mat_<float>(1, 4) << 0, 1, 128, 255);
  const cv::Mat bytes = to_whole_bytes(whole, "SIFT");
  ASSERT_EQ(bytes.type(), CV_8U);
  EXPECT_EQ(bytes.at<uint8_t>(0, 3), 255);
  for (const float bad : {0.5f, 256.0f, -1.0f}) {
    cv::Mat other = whole.clone();
    other.at<float>(0, 1) = bad;
    EXPECT_NE(testing::error_of([&] { to_whole_bytes(other, "SIFT"); }).find("expected a whole number in 0..255"),
              std::string::npos)
        << bad;
  }
}

}  // namespace
}  // namespace obscura
