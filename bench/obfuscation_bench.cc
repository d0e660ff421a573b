// Milliseconds per 1600x1200 image for every obfuscation method, on one thread
// (cv::setNumThreads(1)), and the encodings of a border image. The paper's table (A40 GPU
// + EPYC 7543, per Aachen image): pixelization 19-20 ms, Canny 32 ms, blur 56 ms (81 px)
// / 133 ms (41 px), SAM1 fine borders 2848 ms. BM_BlurExact81 is the full-resolution
// convolution, the baseline for the rate-reduced blur.
//
//   build/obscura_bench --benchmark_filter=Obfuscation

#include <filesystem>
#include <memory>

#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/util/resources.h"

namespace obscura {
namespace {

// A real street photo (Lund) at 1600x1200, or a synthetic scene when the data are absent.
const cv::Mat& test_image() {
  static const cv::Mat image = [] {
    const std::filesystem::path path = data_dir() / "lund/images/01.jpg";
    cv::Mat source;
    if (std::filesystem::exists(path)) {
      source = read_image(path);
    } else {
      source = cv::Mat(768, 1024, CV_8UC3);
      cv::randu(source, 0, 255);
      cv::GaussianBlur(source, source, cv::Size(0, 0), 4);
    }
    cv::Mat resized;
    cv::resize(source, resized, cv::Size(1600, 1200), 0, 0, cv::INTER_CUBIC);
    return resized;
  }();
  return image;
}

void run_method(benchmark::State& state, const std::string& scheme) {
  cv::setNumThreads(1);
  const std::filesystem::path models = models_dir();
  std::unique_ptr<Obfuscator> obfuscator;
  try {
    obfuscator = make_obfuscator(ObfuscationScheme::parse(scheme), models);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  const ObfuscationContext context{models, 0, "01.jpg"};
  const cv::Mat& image = test_image();
  obfuscator->apply(image, context);  // warm-up: lazy allocations, first network run
  for (auto _ : state) {
    ObfuscatedImage result = obfuscator->apply(image, context);
    benchmark::DoNotOptimize(result.image.data);
  }
  state.SetLabel(scheme);
}

#define OBFUSCATION_BENCHMARK(name, scheme)                                     \
  void name(benchmark::State& state) { run_method(state, scheme); }             \
  BENCHMARK(name)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()

OBFUSCATION_BENCHMARK(BM_Obfuscation_Blur41, "blur(ksize=41)");
OBFUSCATION_BENCHMARK(BM_Obfuscation_Blur81, "blur(ksize=81)");
OBFUSCATION_BENCHMARK(BM_Obfuscation_BlurExact41, "blur(ksize=41,exact=1)");
OBFUSCATION_BENCHMARK(BM_Obfuscation_BlurExact81, "blur(ksize=81,exact=1)");
OBFUSCATION_BENCHMARK(BM_Obfuscation_Pixelize10, "pixelize(factor=10)");
OBFUSCATION_BENCHMARK(BM_Obfuscation_Pixelize20, "pixelize(factor=20)");
OBFUSCATION_BENCHMARK(BM_Obfuscation_Canny, "canny");
OBFUSCATION_BENCHMARK(BM_Obfuscation_SegmentCoarseBorders, "segment(granularity=coarse,render=borders)");
OBFUSCATION_BENCHMARK(BM_Obfuscation_SegmentFineBorders, "segment(granularity=fine,render=borders)");
// The cost of placing the borders on the input's own gradient: the same without it.
OBFUSCATION_BENCHMARK(BM_Obfuscation_SegmentFineBordersOnWorkingGrid,
                      "segment(granularity=fine,render=borders,input_borders=0)");
OBFUSCATION_BENCHMARK(BM_Obfuscation_SegmentFineMasks, "segment(granularity=fine,render=masks)");
OBFUSCATION_BENCHMARK(BM_Obfuscation_SegmentFineBordersTextFilter, "segment(granularity=fine,text-filter=1)");
OBFUSCATION_BENCHMARK(BM_Obfuscation_EdgesLdc, "edges-ldc");
OBFUSCATION_BENCHMARK(BM_Obfuscation_AnonymizeSingle, "anonymize(fill=single)");
OBFUSCATION_BENCHMARK(BM_Obfuscation_AnonymizeInpaint, "anonymize(fill=inpaint)");

// The same Canny pipeline built from OpenCV's CLAHE and Canny (identical output, checked in
// obfuscation/canny_detector_test.cc and clahe_test.cc): the baseline for BM_Obfuscation_Canny.
void BM_Obfuscation_CannyOpenCv(benchmark::State& state) {
  cv::setNumThreads(1);
  const cv::Mat& image = test_image();
  const cv::Ptr<cv::CLAHE> clahe = cv::createCLAHE(2.0, cv::Size(8, 8));
  for (auto _ : state) {
    cv::Mat grey, equalized, smoothed, edges;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    clahe->apply(grey, equalized);
    cv::GaussianBlur(equalized, smoothed, cv::Size(3, 3), 0);
    cv::Canny(smoothed, edges, 100, 200, 3, /*L2gradient=*/false);
    cv::Mat inverted = 255 - edges;
    benchmark::DoNotOptimize(inverted.data);
  }
}
BENCHMARK(BM_Obfuscation_CannyOpenCv)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// Encoding the fine-borders image; the bytes counter is the file size.
void encode(benchmark::State& state, ImageFormat format) {
  cv::setNumThreads(1);
  const auto obfuscator = make_obfuscator(ObfuscationScheme::parse("segment(granularity=fine)"), models_dir());
  const cv::Mat borders = obfuscator->apply(test_image(), {models_dir(), 0, "01.jpg"}).image;
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string encoded = encode_image(borders, format);
    bytes = encoded.size();
    benchmark::DoNotOptimize(encoded.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}

void BM_Obfuscation_EncodeBordersJpeg(benchmark::State& state) { encode(state, ImageFormat::jpg); }
void BM_Obfuscation_EncodeBordersBilevelPng(benchmark::State& state) { encode(state, ImageFormat::bilevel_png); }
void BM_Obfuscation_EncodeBordersPbmZst(benchmark::State& state) { encode(state, ImageFormat::pbm_zst); }
BENCHMARK(BM_Obfuscation_EncodeBordersJpeg)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Obfuscation_EncodeBordersBilevelPng)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Obfuscation_EncodeBordersPbmZst)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace obscura
