#!/usr/bin/env bash
# The long variant of the crash-safety tests: `obscura map build` and `obscura eval` SIGKILLed
# at TRIALS seeded random points each (default 20, seed 1); prints the outcomes.
# Usage: scripts/crash_safety.sh [TRIALS] [SEED]   (needs build/ and ../shared/data)
set -euo pipefail
cd "$(dirname "$0")/.."
trials="${1:-20}"
seed="${2:-1}"
cmake --build build -j 2 --target obscura_cli obscura_cli_test >/dev/null
export OBSCURA_CRASH_TRIALS="$trials" OBSCURA_CRASH_SEED="$seed"
status=0
build/obscura_cli_test --gtest_filter='*CrashSafety*' | grep -E 'crash safety:|OK|FAILED|Failure|trial' || status=1
exit $status
