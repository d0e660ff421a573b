#!/usr/bin/env bash
# Downloads the Strecha scenes the demo and the accuracy tables use (fountain-P11 and
# herzjesu-P25, with their laser-registered ground truth) from their public home, openMVG's
# SfM_quality_evaluation repository, and converts them into DIR/strecha/SCENE/{images,sparse}:
# the photos at 1536x1024 and a COLMAP text model (scripts/strecha_to_colmap.py).
#
# Usage: scripts/fetch_data.sh [--from RAW_ROOT] [DIR]   (DIR defaults to ../shared/data)
#   --from RAW_ROOT   use a local copy laid out as the repository is
#                     (RAW_ROOT/Benchmarking_Camera_Calibration_2008/SCENE/{images,gt_dense_cameras}).
# Then run the demo with OBSCURA_DATA=DIR. OBSCURA_FETCH_ONLY_FOUNTAIN=1 skips herzjesu-P25.
#
# Checksums: the raw files' SHA-256 sums are written to DIR/raw/SCENE/SHA256SUMS on the first
# download and checked on every later run, so a changed or damaged file is noticed. They are
# not pinned in this repository: they were never computed from a download here (no network).
# Research use; cite Strecha et al., CVPR 2008 (see ../shared/data/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."

from=""
if [ "${1:-}" = "--from" ]; then
  [ $# -ge 2 ] || { echo "fetch_data: --from needs a folder" >&2; exit 2; }
  from=$2
  shift 2
fi
dir=${1:-../shared/data}
base=${OBSCURA_FETCH_BASE:-https://raw.githubusercontent.com/openMVG/SfM_quality_evaluation/master}
python=/usr/bin/python3
"$python" -c "import cv2, numpy" 2>/dev/null ||
  { echo "fetch_data: $python needs OpenCV and NumPy (Debian: python3-opencv python3-numpy; scripts/setup.sh)" >&2; exit 1; }

fetch_scene() {  # upstream name, our name, image count
  local upstream=$1 scene=$2 count=$3
  local raw="$dir/raw/$scene"
  mkdir -p "$raw/images" "$raw/gt_dense_cameras"
  for ((i = 0; i < count; ++i)); do
    local name
    name=$(printf '%04d.jpg' "$i")
    for file in "images/$name" "gt_dense_cameras/$name.camera"; do
      [ -s "$raw/$file" ] && continue
      if [ -n "$from" ]; then
        local source="$from/Benchmarking_Camera_Calibration_2008/$upstream/$file"
        [ -f "$source" ] || { echo "fetch_data: $source not found" >&2; exit 1; }
        cp "$source" "$raw/$file.part"
      else
        curl -fsSL --retry 3 -o "$raw/$file.part" "$base/Benchmarking_Camera_Calibration_2008/$upstream/$file" ||
          { echo "fetch_data: cannot download $base/Benchmarking_Camera_Calibration_2008/$upstream/$file" >&2; exit 1; }
      fi
      mv "$raw/$file.part" "$raw/$file"
    done
  done
  if [ -f "$raw/SHA256SUMS" ]; then
    (cd "$raw" && sha256sum --quiet -c SHA256SUMS) ||
      { echo "fetch_data: $raw differs from its SHA256SUMS (delete the folder to download again)" >&2; exit 1; }
  else
    (cd "$raw" && find images gt_dense_cameras -type f | sort | xargs sha256sum > SHA256SUMS.part && mv SHA256SUMS.part SHA256SUMS)
  fi
  # Converted into a staging folder and moved into place, so DIR never holds half a scene.
  local out="$dir/strecha/$scene"
  rm -rf "$out.partial"
  "$python" scripts/strecha_to_colmap.py "$raw" "$out.partial" --scale 0.5 || { rm -rf "$out.partial"; exit 1; }
  rm -rf "$out"
  mv "$out.partial" "$out"
}

fetch_scene fountain-P11 fountain-P11 11
[ -n "${OBSCURA_FETCH_ONLY_FOUNTAIN:-}" ] || fetch_scene Herz-Jesus-P25 herzjesu-P25 25
echo "fetch_data: done; run the demo with OBSCURA_DATA=$dir"
