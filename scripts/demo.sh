#!/usr/bin/env bash
# The main job: localize real queries of fountain-P11 (leave-one-out: each photo against a
# map of the other ten) with original images and two obfuscations, and print the recall
# table. Outputs (results.txt, metrics.json, report.html) go to ${OBSCURA_OUT:-out/demo}.
set -euo pipefail
cd "$(dirname "$0")/.."

data=${OBSCURA_DATA:-../shared/data}
scene="$data/strecha/fountain-P11"
if [ ! -d "$scene/images" ] || [ ! -d "$scene/sparse" ]; then
  echo "demo: no evaluation data at $scene." >&2
  echo "  Set OBSCURA_DATA to a folder holding strecha/fountain-P11/{images,sparse}: the Strecha" >&2
  echo "  fountain-P11 photos (EPFL CVLab multi-view data, as redistributed in openMVG's" >&2
  echo "  SfM_quality_evaluation repository) with their ground-truth poses as a COLMAP text model." >&2
  echo "  scripts/fetch_data.sh DIR downloads and converts them; then OBSCURA_DATA=DIR." >&2
  exit 1
fi
out=${OBSCURA_OUT:-out/demo}
jobs=${OBSCURA_JOBS:-$(nproc)}

run() {  # label, then eval options
  local label=$1
  shift
  ./build/obscura eval --images "$scene/images" --model "$scene/sparse" --features sift --solver e5p1 \
    --jobs "$jobs" --out "$out/$label" "$@" | sed -n 2p
}

rows=()
rows+=("$(run original --obfuscation original)")
rows+=("$(run segment-borders --obfuscation segment --set render=borders --set text-filter=1)")
rows+=("$(run canny --obfuscation canny)")

echo
echo "fountain-P11, leave-one-out, SIFT, E5+1 (recall at position / orientation thresholds):"
printf '%-28s %9s %13s %13s %13s %10s %10s %8s\n' "scheme / solver" "localized" "(0.05m,1°)" "(0.25m,2°)" \
  "(1m,5°)" "med. pos" "med. rot" "ms/query"
printf '%s\n' "${rows[@]}"
echo "Reports: $out/*/report.html"
