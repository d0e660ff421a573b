#!/usr/bin/env bash
# Baseline of issue 5: leave-one-out `obscura eval` for every obfuscation method x both
# solvers (E5+1 and LT) on the Strecha scenes, then the recall table in Markdown.
#
#   scripts/baseline.sh [SCENE ...]        default: fountain-P11 herzjesu-P25
#
# Environment: OBSCURA_BIN (default ./build/obscura), OBSCURA_DATA (default ../shared/data),
# OBSCURA_OUT (default out/baseline), OBSCURA_JOBS (default 1), OBSCURA_METHODS (space-
# separated labels of the table below to run, default all), OBSCURA_TABLE_ONLY=1 (only rebuild
# the table from the runs present). A run whose metrics.json exists is
# not repeated, so the script resumes after an interruption; the table is rebuilt from every
# metrics.json found. Outputs: OUT/SCENE/LABEL/SOLVER/{metrics.json,report.html,...},
# OUT/table.md.
set -euo pipefail
cd "$(dirname "$0")/.."

bin=${OBSCURA_BIN:-./build/obscura}
data=${OBSCURA_DATA:-../shared/data}
out=${OBSCURA_OUT:-out/baseline}
jobs=${OBSCURA_JOBS:-1}
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(fountain-P11 herzjesu-P25)

# label|obfuscation options. labels-* render label maps that segment writes with
# --labels-out (the data sets carry no SAM / Mask2Former maps): they exercise the labels
# method on the same segments as segment-*.
methods=(
  "original|--obfuscation original"
  "blur-41|--obfuscation blur --set ksize=41"
  "blur-81|--obfuscation blur --set ksize=81"
  "pixelize-10|--obfuscation pixelize --set factor=10"
  "pixelize-20|--obfuscation pixelize --set factor=20"
  "canny|--obfuscation canny"
  "edges-ldc|--obfuscation edges-ldc"
  "segment-fine-borders|--obfuscation segment --set granularity=fine --set render=borders"
  "segment-coarse-borders|--obfuscation segment --set granularity=coarse --set render=borders"
  "segment-fine-masks|--obfuscation segment --set granularity=fine --set render=masks"
  "segment-coarse-masks|--obfuscation segment --set granularity=coarse --set render=masks"
  "segment-fine-borders-text|--obfuscation segment --set granularity=fine --set render=borders --set text-filter=1"
  "segment-fine-masks-text|--obfuscation segment --set granularity=fine --set render=masks --set text-filter=1"
  "anonymize-box|--obfuscation anonymize"
  "anonymize-inpaint|--obfuscation anonymize --set fill=inpaint"
  "labels-random|--obfuscation labels --set dir=@LABELS@ --set render=random"
  "labels-borders|--obfuscation labels --set dir=@LABELS@ --set render=borders"
)
solvers=(e5p1 lt)

selected() {  # label
  [ -z "${OBSCURA_METHODS:-}" ] && return 0
  [[ " $OBSCURA_METHODS " == *" $1 "* ]]
}

for scene in "${scenes[@]}"; do
  [ "${OBSCURA_TABLE_ONLY:-0}" = 1 ] && break
  root="$data/strecha/$scene"
  if [ ! -d "$root/images" ] || [ ! -d "$root/sparse" ]; then
    echo "baseline: no scene at $root (set OBSCURA_DATA to the folder holding strecha/$scene)" >&2
    exit 1
  fi
  labels="$out/$scene/label-maps"
  for entry in "${methods[@]}"; do
    label=${entry%%|*}
    options=${entry#*|}
    selected "$label" || continue
    if [[ $options == *@LABELS@* ]]; then
      if [ ! -d "$labels" ]; then
        "$bin" --quiet obfuscate --method segment --set granularity=fine --jobs "$jobs" --labels-out "$labels.tmp" \
          --out "$out/$scene/label-maps-render" "$root/images" > /dev/null
        mv "$labels.tmp" "$labels"
      fi
      options=${options//@LABELS@/$labels}
    fi
    for solver in "${solvers[@]}"; do
      dir="$out/$scene/$label/$solver"
      [ -f "$dir/metrics.json" ] && continue
      echo "baseline: $scene $label $solver" >&2
      # shellcheck disable=SC2086  # options are words by design
      # Both solvers localize against one map per method.
      "$bin" --quiet eval --images "$root/images" --model "$root/sparse" --features sift --solver "$solver" \
        --map "$out/$scene/$label/map.obscura" --jobs "$jobs" --out "$dir" $options | sed -n 2p >&2
    done
  done
done

# The table, from whatever has finished.
{
  echo "| scene | method | solver | localized | (5cm,1°) | (25cm,2°) | (1m,5°) | median pos. (m) | median rot. (°) | ms/query |"
  echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
  for scene in "${scenes[@]}"; do
    for entry in "${methods[@]}"; do
      label=${entry%%|*}
      for solver in "${solvers[@]}"; do
        metrics="$out/$scene/$label/$solver/metrics.json"
        [ -f "$metrics" ] || continue
        jq -r --arg scene "$scene" --arg method "$label" --arg solver "$solver" '
          def num(d): if . == null then "inf" else (. * pow(10; d) | round / pow(10; d) | tostring) end;
          [$scene, $method, $solver, "\(.localized)/\(.queries)",
           (.recall["0.05m_1deg"] | num(3)), (.recall["0.25m_2deg"] | num(3)), (.recall["1m_5deg"] | num(3)),
           (.median_position_error_m | num(3)), (.median_orientation_error_deg | num(2)),
           ([.per_query[].time_ms] | add / length | round | tostring)]
          | "| " + join(" | ") + " |"' "$metrics"
      done
    done
  done
} > "$out/table.md"
cat "$out/table.md"
