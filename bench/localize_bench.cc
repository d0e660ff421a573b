// One whole query, as `obscura localize` runs it after loading the map: obfuscation, the
// retrieval descriptor, extraction, retrieval, matching, re-ranking and the pose.
//   build/obscura_bench --benchmark_filter=LocalizeQuery
// BM_LocalizeQuery/<scheme>/<solver>/<threads>: fountain-P11's 0005.jpg against a map of
// the other ten references. The maps are built once into $OBSCURA_BENCH_MAPS (default
// <temp>/obscura_bench_maps; delete a file there to rebuild it after a change of its
// features). The counters are the stages' milliseconds of the last iteration; the
// threads-1 runs are the baseline of the same process.
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>

#include "obscura/io/colmap_model.h"
#include "obscura/io/image_codec.h"
#include "obscura/localization/localizer.h"
#include "obscura/map/map_builder.h"
#include "obscura/obfuscation/scheme.h"
#include "obscura/util/resources.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

constexpr const char* kQuery = "0005.jpg";

fs::path scene_dir() { return data_dir() / "strecha" / "fountain-P11"; }

fs::path bench_maps_dir() {
  const char* configured = std::getenv("OBSCURA_BENCH_MAPS");
  return configured ? fs::path(configured) : fs::temp_directory_path() / "obscura_bench_maps";
}

// The localizer of a fountain-P11 map without the query, built on first use.
const Localizer& localizer_for(const std::string& scheme) {
  static std::map<std::string, std::unique_ptr<Localizer>> localizers;
  std::unique_ptr<Localizer>& localizer = localizers[scheme];
  if (localizer) return *localizer;
  const fs::path map_path = bench_maps_dir() / ("fountain-P11-" + scheme + ".obscura");
  if (!fs::exists(map_path)) {
    fs::create_directories(map_path.parent_path());
    MapBuildOptions build;
    build.images_dir = scene_dir() / "images";
    build.model_dir = scene_dir() / "sparse";
    build.obfuscation = ObfuscationScheme::parse(scheme);
    build.retrieval.extractor_params = retrieval_extractor_defaults(build.obfuscation.method);  // as `map build`
    build.jobs = 2;
    build.models_dir = models_dir();
    build.exclude = {kQuery};
    build_map(build, map_path);
  }
  localizer = std::make_unique<Localizer>(map_path, LocalizerSetup{models_dir(), {}});
  return *localizer;
}

void BM_LocalizeQuery(benchmark::State& state, const std::string& scheme, PoseSolver solver) {
  if (!fs::exists(scene_dir())) {
    state.SkipWithError(("needs the fountain-P11 scene at " + scene_dir().string()).c_str());
    return;
  }
  const ColmapModel model = read_colmap_model(scene_dir() / "sparse");
  const ColmapImage* image = model.find_image(kQuery);
  QueryInput query;
  query.name = kQuery;
  query.image = read_image(scene_dir() / "images" / kQuery);
  query.camera = model.camera_of(*image);
  LocalizeOptions options;
  options.solver = solver;
  options.threads = static_cast<int>(state.range(0));
  const Localizer& localizer = localizer_for(scheme);
  LocalizationResult result;
  for (auto _ : state) {
    result = localizer.localize(query, options);
    benchmark::DoNotOptimize(result.cam_from_world);
  }
  if (!result.localized) state.SkipWithError(("not localized: " + result.reason).c_str());
  const StageTimings& t = result.timings;
  for (const auto& [name, ms] : {std::pair{"obfuscate_ms", t.obfuscate_ms}, {"descriptor_ms", t.descriptor_ms},
                                 {"extract_ms", t.extract_ms}, {"retrieve_ms", t.retrieve_ms},
                                 {"match_ms", t.match_ms}, {"rerank_ms", t.rerank_ms}, {"pose_ms", t.pose_ms}}) {
    state.counters[name] = ms;
  }
  state.counters["inliers"] = result.num_inliers;
}

BENCHMARK_CAPTURE(BM_LocalizeQuery, original/e5p1, std::string("original"), PoseSolver::kE5p1)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_LocalizeQuery, original/lt, std::string("original"), PoseSolver::kLocalTriangulation)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_LocalizeQuery, canny/e5p1, std::string("canny"), PoseSolver::kE5p1)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_LocalizeQuery, canny/lt, std::string("canny"), PoseSolver::kLocalTriangulation)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_LocalizeQuery, segment/e5p1, std::string("segment"), PoseSolver::kE5p1)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_LocalizeQuery, segment/lt, std::string("segment"), PoseSolver::kLocalTriangulation)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
// The service's default solver.
BENCHMARK_CAPTURE(BM_LocalizeQuery, segment/e5p1+lt, std::string("segment"), PoseSolver::kE5p1ThenLt)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace obscura
