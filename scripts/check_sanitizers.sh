#!/usr/bin/env bash
# Builds Obscura with AddressSanitizer + UndefinedBehaviorSanitizer (GCC) into build-asan/ and
# runs the test suite there. Any sanitizer report fails the run (halt_on_error / no recovery).
# Usage: scripts/check_sanitizers.sh [--subset] [--jobs N] [--build-dir DIR] [-- CTEST_ARGS...]
#   --subset  the CI subset: only the parsers of untrusted input (images, COLMAP models, map
#             files, hloc HDF5, label maps, pose files, parameters, request limits) and their
#             tests, built into build-asan-subset (cmake -DOBSCURA_PARSERS_ONLY=ON): minutes.
set -euo pipefail
cd "$(dirname "$0")/.."

jobs=2
build_dir=""
subset=0
ctest_extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --subset) subset=1 ;;
    --jobs) jobs="$2"; shift ;;
    --build-dir) build_dir="$2"; shift ;;
    --) shift; ctest_extra=("$@"); break ;;
    *) echo "check_sanitizers.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done

[ -n "$build_dir" ] || { [ "$subset" = 1 ] && build_dir=build-asan-subset || build_dir=build-asan; }
launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)

# -O1 keeps the geometry tests fast enough under ASan; -g1 gives file:line in every report.
sanitize_flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Sanitize \
  -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -g1 $sanitize_flags" \
  -DCMAKE_C_FLAGS_SANITIZE="-O1 -g1 $sanitize_flags" \
  -DCMAKE_EXE_LINKER_FLAGS_SANITIZE="$sanitize_flags" \
  -DOBSCURA_BUILD_BENCHMARKS=OFF -DOBSCURA_PARSERS_ONLY=$([ "$subset" = 1 ] && echo ON || echo OFF) \
  -DCMAKE_DISABLE_PRECOMPILE_HEADERS=ON "${launcher[@]}" >/dev/null

suppressions="$PWD/scripts/sanitizers"
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:detect_stack_use_after_return=0:strict_string_checks=0:${ASAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$suppressions/lsan.supp:print_suppressions=0:${LSAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$suppressions/ubsan.supp:${UBSAN_OPTIONS:-}"

start=$(date +%s)
cmake --build "$build_dir" -j "$jobs"
built=$(date +%s)
echo "sanitizers: build took $((built - start)) s"

log="$build_dir/sanitizer-ctest.log"
status=0
ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" "${ctest_extra[@]}" 2>&1 | tee "$log" || status=1
echo "sanitizers: tests took $(($(date +%s) - built)) s"
reports=$(grep -cE 'ERROR: (Address|Leak)Sanitizer|runtime error:' "$log" || true)
echo "sanitizers: $reports report(s)"
if [ "$reports" != 0 ]; then
  grep -E 'ERROR: (Address|Leak)Sanitizer|runtime error:' "$log" | sort | uniq -c | sort -rn | head -40
  status=1
fi
exit $status
