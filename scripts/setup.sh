#!/usr/bin/env bash
# Installs the Debian 12 packages Obscura needs (idempotent) and builds Release into build/.
# Usage: scripts/setup.sh [--no-install] [--jobs N]
set -euo pipefail
cd "$(dirname "$0")/.."

install=1
jobs=$(nproc)
while [ $# -gt 0 ]; do
  case "$1" in
    --no-install) install=0 ;;
    --jobs) jobs="$2"; shift ;;
    *) echo "setup.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done

packages=(
  build-essential cmake pkg-config
  libgtest-dev libbenchmark-dev
  libopencv-dev libopencv-contrib-dev
  libeigen3-dev libsqlite3-dev libcpp-httplib-dev nlohmann-json3-dev libcli11-dev
  libfmt-dev libspdlog-dev libpng-dev libjpeg-dev libzstd-dev libfaiss-dev libhdf5-dev
  libtesseract-dev tesseract-ocr-eng fonts-dejavu-core fonts-dejavu-extra wbritish chromium
  colmap darknet
)

if [ "$install" = 1 ]; then
  missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    sudo_cmd=""
    [ "$(id -u)" = 0 ] || sudo_cmd="sudo"
    echo "setup: installing ${missing[*]}"
    $sudo_cmd apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$jobs"
