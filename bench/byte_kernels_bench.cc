// Byte (uint8 SIFT) against float descriptors, in one run so that ratios are same-run:
//   build/obscura_bench --benchmark_filter='SiftDotProducts|SiftMatch'
// BM_SiftDotProducts: every dot product of 6400 query with 6400 database SIFT descriptors,
// in the 48-row blocks the neighbour search uses: the float kernel, then each byte
// kernel the CPU has. BM_SiftMatch: match_features end to end (brute force, mutual, ratio
// 0.8) on the same descriptors as float copies (the previous path) and as bytes, with the
// distance rows scanned by the portable loops (vectorized_scan:0) and by the fused AVX2 pass.
// Descriptors are fountain-P11's 0004/0005 SIFT: as extracted for the match, rows cycled
// to 6400 (what the largest images give) for the dot products; without ../shared/data
// it reports an error.
#include <algorithm>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>

#include "obscura/features/byte_dot_products.h"
#include "obscura/features/dot_products.h"
#include "obscura/features/extractor.h"
#include "obscura/features/matcher.h"
#include "obscura/util/resources.h"

namespace obscura {
namespace {

constexpr int kSiftCount = 6400;
constexpr int kBlockRows = 48;

// The SIFT of one fountain-P11 image (bytes).
const Features& sift_of(const std::string& image) {
  static std::map<std::string, Features> cache;
  auto it = cache.find(image);
  if (it != cache.end()) return it->second;
  const cv::Mat photo =
      cv::imread((data_dir() / "strecha" / "fountain-P11" / "images" / image).string(), cv::IMREAD_COLOR);
  if (photo.empty()) throw std::runtime_error("fountain-P11 images not found under " + data_dir().string());
  return cache.emplace(image, make_extractor("sift", Params(), "")->extract(photo)).first->second;
}

// The descriptor rows of `features` cycled to kSiftCount rows.
cv::Mat cycled_rows(const Features& features) {
  cv::Mat rows(kSiftCount, features.descriptors.cols, features.descriptors.type());
  for (int r = 0; r < kSiftCount; ++r) features.descriptors.row(r % features.descriptors.rows).copyTo(rows.row(r));
  return rows;
}

Features as_float(const Features& bytes) {
  Features copy = bytes;
  bytes.descriptors.convertTo(copy.descriptors, CV_32F);
  copy.descriptor_kind = DescriptorKind::kFloat;
  return copy;
}

// Kernel index: 0 float, 1 + ByteKernel for the byte kernels.
const char* kernel_label(int64_t index) {
  return index == 0 ? "float" : byte_kernel_name(static_cast<ByteKernel>(index - 1));
}

// Labels the run with its kernel and gives the SIFT of fountain 0004 and 0005, or skips
// the run (kernel not on this CPU, data absent) and gives nothing.
std::optional<std::pair<const Features*, const Features*>> pair_for_kernel(benchmark::State& state, int64_t index) {
  state.SetLabel(kernel_label(index));
  if (index > 0 && !byte_kernel_supported(static_cast<ByteKernel>(index - 1))) {
    state.SkipWithError("this CPU lacks the kernel's instructions");
    return std::nullopt;
  }
  try {
    return std::pair{&sift_of("0004.jpg"), &sift_of("0005.jpg")};
  } catch (const std::exception& error) {
    state.SkipWithError(error.what());
    return std::nullopt;
  }
}

void BM_SiftDotProducts(benchmark::State& state) {
  const int64_t index = state.range(0);
  const auto pair = pair_for_kernel(state, index);
  if (!pair) return;
  const auto [query, database] = *pair;
  const cv::Mat q = cycled_rows(*query), db = cycled_rows(*database);
  const int dim = q.cols;
  std::vector<float> block(static_cast<size_t>(kBlockRows) * kSiftCount);
  if (index == 0) {
    cv::Mat q_float, db_float;
    q.convertTo(q_float, CV_32F);
    db.convertTo(db_float, CV_32F);
    const PackedDescriptors packed(db_float.ptr<float>(), kSiftCount, dim);
    for (auto _ : state) {
      for (int row0 = 0; row0 < kSiftCount; row0 += kBlockRows) {
        dot_products(q_float.ptr<float>(row0), std::min(kBlockRows, kSiftCount - row0), packed, block.data(),
                     kSiftCount);
      }
      benchmark::DoNotOptimize(block.data());
    }
  } else {
    const PackedByteDescriptors packed(db.ptr<uint8_t>(), kSiftCount, dim, static_cast<ByteKernel>(index - 1));
    for (auto _ : state) {
      for (int row0 = 0; row0 < kSiftCount; row0 += kBlockRows) {
        byte_dot_products(q.ptr<uint8_t>(row0), std::min(kBlockRows, kSiftCount - row0), packed, block.data(),
                          kSiftCount);
      }
      benchmark::DoNotOptimize(block.data());
    }
  }
  state.counters["products"] = benchmark::Counter(static_cast<double>(kSiftCount) * kSiftCount * dim,
                                                  benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SiftDotProducts)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

void BM_SiftMatch(benchmark::State& state) {
  const int64_t index = state.range(0);
  const auto pair = pair_for_kernel(state, index);
  if (!pair) return;
  const auto [query, database] = *pair;
  const Features q = index == 0 ? as_float(*query) : *query;
  const Features db = index == 0 ? as_float(*database) : *database;
  MatcherOptions options = MatcherOptions::for_extractor("sift");
  options.search = "brute";
  if (index > 0) options.neighbor.byte_kernel = static_cast<ByteKernel>(index - 1);
  options.neighbor.vectorized_scan = state.range(1) == 1;
  size_t matches = 0;
  for (auto _ : state) {
    const std::vector<Match> m = match_features(q, db, options);
    matches = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["keypoints"] = static_cast<double>(q.size());
  state.counters["matches"] = static_cast<double>(matches);
}
BENCHMARK(BM_SiftMatch)
    ->ArgsProduct({benchmark::CreateDenseRange(0, 3, 1), {0, 1}})
    ->ArgNames({"kernel", "vectorized_scan"})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace obscura
