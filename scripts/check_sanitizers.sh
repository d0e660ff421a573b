#!/usr/bin/env bash
# Builds Obscura with AddressSanitizer + UndefinedBehaviorSanitizer (GCC) into build-asan/ and
# runs the test suite there. Any sanitizer report fails the run (halt_on_error / no recovery).
# Usage: scripts/check_sanitizers.sh [--subset] [--jobs N] [--build-dir DIR] [-- CTEST_ARGS...]
#   --subset  the CI subset: the parsers and file formats that read untrusted bytes, the map
#             build/resume path and the eval outputs (a few minutes after the build).
set -euo pipefail
cd "$(dirname "$0")/.."

jobs=2
build_dir=build-asan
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

launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)

# -O1 keeps the geometry tests fast enough under ASan; -g1 gives file:line in every report.
sanitize_flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Sanitize \
  -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -g1 $sanitize_flags" \
  -DCMAKE_C_FLAGS_SANITIZE="-O1 -g1 $sanitize_flags" \
  -DCMAKE_EXE_LINKER_FLAGS_SANITIZE="$sanitize_flags" \
  -DOBSCURA_BUILD_BENCHMARKS=OFF -DCMAKE_DISABLE_PRECOMPILE_HEADERS=ON "${launcher[@]}" >/dev/null

suppressions="$PWD/scripts/sanitizers"
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:detect_stack_use_after_return=0:strict_string_checks=0:${ASAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$suppressions/lsan.supp:print_suppressions=0:${LSAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$suppressions/ubsan.supp:${UBSAN_OPTIONS:-}"

# The subset: the test binaries of the stages that parse untrusted input or write files that
# must survive a crash, filtered to the tests that run in seconds under ASan.
subset_targets=(obscura_cli obscura_io_test obscura_util_test obscura_service_test obscura_localization_test obscura_eval_test)
subset_regex='^(ColmapModel|HlocH5|ImageCodec|LabelMapCodec|ImageFiles|PoseFile|SqliteDatabase|Blob|Params|RequestParsing|PrivacyGuard|Limits|ServiceError|ApiKey|MapDatabase|MapConfig|MapBuilder|CrashSafety|EvaluationOutput|Defect)'

start=$(date +%s)
if [ "$subset" = 1 ]; then
  cmake --build "$build_dir" -j "$jobs" --target "${subset_targets[@]}"
else
  cmake --build "$build_dir" -j "$jobs"
fi
built=$(date +%s)
echo "sanitizers: build took $((built - start)) s"

log="$build_dir/sanitizer-ctest.log"
status=0
if [ "$subset" = 1 ]; then
  ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" -R "$subset_regex" "${ctest_extra[@]}" 2>&1 | tee "$log" || status=1
else
  ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" "${ctest_extra[@]}" 2>&1 | tee "$log" || status=1
fi
echo "sanitizers: tests took $(($(date +%s) - built)) s"
reports=$(grep -cE 'ERROR: (Address|Leak)Sanitizer|runtime error:' "$log" || true)
echo "sanitizers: $reports report(s)"
if [ "$reports" != 0 ]; then
  grep -E 'ERROR: (Address|Leak)Sanitizer|runtime error:' "$log" | sort | uniq -c | sort -rn | head -40
  status=1
fi
exit $status
