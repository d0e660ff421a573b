// Loading a map for localization (LoadedMap: metadata, every reference's features, the
// retrieval index), e.g. a 1,000-reference map written by scripts/replicate_map.py:
//   OBSCURA_BENCH_MAP=big.obscura build/obscura_bench --benchmark_filter=LoadMap
// Without OBSCURA_BENCH_MAP it reports an error instead of a time.
#include <cstdlib>
#include <filesystem>

#include <benchmark/benchmark.h>

#include "obscura/map/loaded_map.h"
#include "obscura/util/resources.h"

namespace obscura {
namespace {

void BM_LoadMap(benchmark::State& state) {
  const char* path = std::getenv("OBSCURA_BENCH_MAP");
  if (!path || !std::filesystem::is_regular_file(path)) {
    state.SkipWithError("set OBSCURA_BENCH_MAP to a map file (scripts/replicate_map.py writes a large one)");
    return;
  }
  size_t references = 0, descriptor_bytes = 0;
  for (auto _ : state) {
    const LoadedMap map(path, models_dir());
    references = map.references.size();
    descriptor_bytes = 0;
    for (const LoadedReference& reference : map.references) {
      descriptor_bytes += reference.features.descriptors.total() * reference.features.descriptors.elemSize();
    }
    benchmark::DoNotOptimize(map.references.data());
  }
  state.counters["references"] = static_cast<double>(references);
  state.counters["descriptor_MB"] = static_cast<double>(descriptor_bytes) / 1e6;
}
BENCHMARK(BM_LoadMap)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace obscura
