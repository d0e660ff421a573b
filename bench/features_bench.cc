// Local feature extraction, matching and retrieval timings.
//   build/obscura_bench --benchmark_filter='Extract|Match|Retrieval'
// Extraction and matching use fountain-P11 images when ../shared/data is there (else a
// synthetic texture of the same size); retrieval uses synthetic clustered descriptors.
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "obscura/features/dot_products.h"
#include "obscura/features/extractor.h"
#include "obscura/features/matcher.h"
#include "obscura/retrieval/retrieval_index.h"
#include "obscura/util/random.h"
#include "obscura/util/resources.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

cv::Mat synthetic_image(uint64_t seed) {
  Random rng(seed);
  cv::Mat noise(1024, 1536, CV_32F);
  for (int y = 0; y < noise.rows; ++y) {
    for (int x = 0; x < noise.cols; ++x) noise.at<float>(y, x) = static_cast<float>(rng.uniform());
  }
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 3.0);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  cv::Mat image;
  noise.convertTo(image, CV_8U);
  return image;
}

// A 1536×1024 image: fountain-P11's when available.
const cv::Mat& test_image(int which) {
  static std::map<int, cv::Mat> images;
  cv::Mat& image = images[which];
  if (image.empty()) {
    const fs::path path = data_dir() / "strecha" / "fountain-P11" / "images" /
                          (which == 0 ? "0004.jpg" : "0005.jpg");
    image = cv::imread(path.string(), cv::IMREAD_COLOR);
    if (image.empty()) image = synthetic_image(which + 1);
  }
  return image;
}

std::unique_ptr<FeatureExtractor> extractor(const std::string& name, const std::vector<std::string>& settings = {}) {
  return make_extractor(name, Params::parse(settings), models_dir());
}

void BM_Extract(benchmark::State& state, const std::string& name, const std::vector<std::string>& settings) {
  std::unique_ptr<FeatureExtractor> e;
  try {
    e = extractor(name, settings);
  } catch (const std::exception& error) {
    state.SkipWithError(error.what());
    return;
  }
  const cv::Mat& image = test_image(0);
  size_t keypoints = 0;
  for (auto _ : state) {
    const Features f = e->extract(image);
    keypoints = f.size();
    benchmark::DoNotOptimize(f.keypoints.data());
  }
  state.counters["keypoints"] = static_cast<double>(keypoints);
}
using Settings = std::vector<std::string>;
BENCHMARK_CAPTURE(BM_Extract, sift, std::string("sift"), Settings{})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Extract, rootsift, std::string("rootsift"), Settings{})->Unit(benchmark::kMillisecond);
// The retrieval descriptor's features on a downscaled photo (--retrieval-feature-set).
BENCHMARK_CAPTURE(BM_Extract, rootsift_max_size_640, std::string("rootsift"), Settings{"max_size=640"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Extract, akaze, std::string("akaze"), Settings{})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Extract, orb, std::string("orb"), Settings{})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Extract, xfeat_tile, std::string("xfeat"), Settings{"mode=tile"})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Extract, xfeat_resize, std::string("xfeat"), Settings{"mode=resize"})
    ->Unit(benchmark::kMillisecond);

// Features of the benchmark pair, extracted once per extractor.
const std::pair<Features, Features>& pair_features(const std::string& name) {
  static std::map<std::string, std::pair<Features, Features>> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    const auto e = extractor(name);
    it = cache.emplace(name, std::pair{e->extract(test_image(0)), e->extract(test_image(1))}).first;
  }
  return it->second;
}

void BM_Match(benchmark::State& state, const std::string& name, const std::string& search) {
  const std::pair<Features, Features>* features = nullptr;
  try {
    features = &pair_features(name);
  } catch (const std::exception& error) {
    state.SkipWithError(error.what());
    return;
  }
  MatcherOptions options = MatcherOptions::for_extractor(name);
  options.search = search;
  size_t matches = 0;
  for (auto _ : state) {
    const std::vector<Match> m = match_features(features->first, features->second, options);
    matches = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["keypoints"] = static_cast<double>(features->first.size());
  state.counters["matches"] = static_cast<double>(matches);
}
BENCHMARK_CAPTURE(BM_Match, sift_brute, std::string("sift"), std::string("brute"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Match, sift_flann, std::string("sift"), std::string("flann"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Match, orb_brute, std::string("orb"), std::string("brute"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Match, orb_lsh, std::string("orb"), std::string("flann"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Match, akaze_brute, std::string("akaze"), std::string("brute"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Match, xfeat_brute, std::string("xfeat"), std::string("brute"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Match, xfeat_flann, std::string("xfeat"), std::string("flann"))->Unit(benchmark::kMillisecond);

// Where FLANN starts to pay: `n` random 128-D descriptors against noisy copies of them.
void BM_MatchSynthetic(benchmark::State& state, const std::string& search) {
  const int n = static_cast<int>(state.range(0));
  Random rng(3);
  Features a, b;
  a.descriptors.create(n, 128, CV_32F);
  b.descriptors.create(n, 128, CV_32F);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < 128; ++d) {
      a.descriptors.at<float>(i, d) = static_cast<float>(rng.normal());
      b.descriptors.at<float>(i, d) = a.descriptors.at<float>(i, d) + 0.2f * static_cast<float>(rng.normal());
    }
  }
  a.keypoints.resize(n);
  b.keypoints.resize(n);
  MatcherOptions options;
  options.search = search;
  size_t matches = 0;
  for (auto _ : state) {
    const std::vector<Match> m = match_features(a, b, options);
    matches = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["matches"] = static_cast<double>(matches);
}
BENCHMARK_CAPTURE(BM_MatchSynthetic, brute, std::string("brute"))
    ->Arg(5000)->Arg(20000)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_MatchSynthetic, flann, std::string("flann"))
    ->Arg(5000)->Arg(20000)->Unit(benchmark::kMillisecond)->Iterations(1);

// The descriptor dot products that dominate brute-force float matching: 8192 x 8192 SIFT-like
// (whole numbers 0..255, 128-D), in blocks of 256 queries as the matcher runs them; the
// portable kernel (Eigen's product in this -march-free build) is the baseline.
void BM_DotProducts(benchmark::State& state, DotProductKernel kernel) {
  constexpr int kCount = 8192, kDim = 128, kBlockRows = 256;
  Random rng(9);
  std::vector<float> queries(static_cast<size_t>(kCount) * kDim), database(queries.size());
  for (float& value : queries) value = static_cast<float>(rng.uniform_index(256));
  for (float& value : database) value = static_cast<float>(rng.uniform_index(256));
  std::vector<float> block(static_cast<size_t>(kBlockRows) * kCount);
  for (auto _ : state) {
    const PackedDescriptors packed(database.data(), kCount, kDim, kernel);
    for (int row0 = 0; row0 < kCount; row0 += kBlockRows) {
      dot_products(queries.data() + static_cast<size_t>(row0) * kDim, kBlockRows, packed, block.data(), kCount);
      benchmark::DoNotOptimize(block.data());
    }
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * kCount * kCount * kDim * 1e-9 * state.iterations(),
                                                 benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_DotProducts, fastest, DotProductKernel::kFastest)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DotProducts, portable, DotProductKernel::kPortable)->Unit(benchmark::kMillisecond);

constexpr int kGlobalDim = 2048;  // EigenPlaces' descriptor length in the paper

// `n` unit descriptors around 200 centres (places), as real maps cluster.
const GlobalDescriptorSet& synthetic_map(int n) {
  static std::map<int, GlobalDescriptorSet> sets;
  GlobalDescriptorSet& set = sets[n];
  if (set.names.empty()) {
    Random rng(42);
    RowMatrixXf centres(200, kGlobalDim);
    for (Eigen::Index i = 0; i < centres.size(); ++i) centres.data()[i] = static_cast<float>(rng.normal());
    set.method = "bench";
    set.descriptors.resize(n, kGlobalDim);
    for (int i = 0; i < n; ++i) {
      const int c = static_cast<int>(rng.uniform_index(200));
      for (int d = 0; d < kGlobalDim; ++d) {
        set.descriptors(i, d) = centres(c, d) + 0.7f * static_cast<float>(rng.normal());
      }
      set.names.push_back(std::to_string(i));
    }
  }
  return set;
}

void BM_Retrieval(benchmark::State& state, const std::string& backend, const std::string& index_type) {
  const int n = static_cast<int>(state.range(0));
  RetrievalOptions options;
  options.backend = backend;
  options.faiss_index = index_type;
  options.ivf_lists = 256;
  options.ivf_probes = 16;
  const RetrievalIndex index(synthetic_map(n), options);
  Random rng(7);
  Eigen::VectorXf query(kGlobalDim);
  for (int d = 0; d < kGlobalDim; ++d) query[d] = static_cast<float>(rng.normal());
  for (auto _ : state) {
    const auto hits = index.search(query, 20, "bench");
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["images"] = n;
}
BENCHMARK_CAPTURE(BM_Retrieval, brute, std::string("brute"), std::string("flat"))
    ->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Retrieval, faiss_flat, std::string("faiss"), std::string("flat"))
    ->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Retrieval, faiss_ivf, std::string("faiss"), std::string("ivf"))
    ->Arg(10000)->Arg(100000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace obscura
