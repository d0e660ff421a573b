#!/usr/bin/env bash
# Builds the libFuzzer targets (clang-14, ASan + UBSan) into build-fuzz/ and runs each one,
# one after the other on one core, for SECONDS; prints executions and findings per target.
# Usage: scripts/fuzz.sh SECONDS [TARGET...]   (targets: image_decode privacy_guard
#   localize_request colmap_text colmap_binary map_database hloc_h5 label_map params)
#        scripts/fuzz.sh --build-only            (compile every target and the seed maker; CI)
# Corpora grow in build-fuzz/corpus/TARGET (seeded from ../shared/data, never committed);
# crashes land in build-fuzz/findings/TARGET; every run is appended to build-fuzz/fuzz-runs.tsv.
set -euo pipefail
cd "$(dirname "$0")/.."

build_only=0
if [ "${1:-}" = --build-only ]; then
  build_only=1
  set -- 0
fi
if [ $# -lt 1 ] || ! [[ "$1" =~ ^[0-9]+$ ]]; then
  echo "usage: scripts/fuzz.sh SECONDS [TARGET...] | --build-only" >&2
  exit 2
fi
seconds="$1"
shift
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(image_decode privacy_guard colmap_text colmap_binary map_database hloc_h5 label_map params localize_request)

for tool in clang++-14 clang-14; do
  command -v "$tool" >/dev/null || { echo "fuzz.sh: $tool missing; run scripts/setup.sh --fuzz" >&2; exit 1; }
done
build=build-fuzz
if [ ! -f "$build/CMakeCache.txt" ]; then
  launcher=()
  command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
  cmake -S . -B "$build" -DOBSCURA_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 \
    -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 -DCMAKE_DISABLE_PRECOMPILE_HEADERS=ON "${launcher[@]}" >/dev/null
fi
cmake --build "$build" -j "${FUZZ_BUILD_JOBS:-2}" --target obscura_fuzz_seeds "${targets[@]/%/_fuzz}"
if [ "$build_only" = 1 ]; then
  echo "fuzz.sh: built ${#targets[@]} targets and the seed maker in $build"
  exit 0
fi

data="${OBSCURA_DATA:-$PWD/../shared/data}"
seeds="$build/seeds"
if [ ! -d "$seeds" ]; then
  [ -d "$data" ] || { echo "fuzz.sh: $data not found (set OBSCURA_DATA) for the seed inputs" >&2; exit 1; }
  ASAN_OPTIONS=detect_leaks=0 "$build/fuzz/obscura_fuzz_seeds" "$data" "$seeds"
fi

export ASAN_OPTIONS="detect_leaks=1:${ASAN_OPTIONS:-}"
# The same suppressions as the sanitizer suite (leaks inside libraries, each with its reason).
export LSAN_OPTIONS="suppressions=$PWD/scripts/sanitizers/lsan.supp:print_suppressions=0:${LSAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
printf '%-18s %8s %12s %9s %9s\n' target seconds executions exec/s findings
status=0
for target in "${targets[@]}"; do
  corpus="$build/corpus/$target"
  findings="$build/findings/$target"
  mkdir -p "$corpus" "$findings"
  [ -d "$seeds/$target" ] && cp -n "$seeds/$target"/* "$corpus"/ 2>/dev/null || true
  dict=()
  [ -f "fuzz/dictionaries/$target.dict" ] && dict=(-dict="fuzz/dictionaries/$target.dict")
  before=$(find "$findings" -type f | wc -l)
  log="$build/findings/$target.log"
  start=$(date +%s)
  # One process, one core; a finding stops the run (its input is in $findings).
  "$build/fuzz/${target}_fuzz" "$corpus" "${dict[@]}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2560 \
    -malloc_limit_mb=2048 -max_len=65536 -print_final_stats=1 -artifact_prefix="$findings/" >"$log" 2>&1 || status=1
  elapsed=$(($(date +%s) - start))
  executions=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  found=$(($(find "$findings" -type f | wc -l) - before))
  printf '%-18s %8d %12s %9s %9d\n' "$target" "$elapsed" "${executions:-0}" "${rate:-0}" "$found"
  printf '%s\t%s\t%d\t%s\t%d\n' "$(date -u +%FT%TZ)" "$target" "$elapsed" "${executions:-0}" "$found" >>"$build/fuzz-runs.tsv"
  if [ "$found" != 0 ]; then
    grep -E 'ERROR: |runtime error:|SUMMARY' "$log" | head -5
  fi
done
exit $status
