#!/usr/bin/env bash
# Installs the Debian 12 packages Obscura needs (idempotent) and builds Release into build/.
# Usage: scripts/setup.sh [--no-install] [--jobs N] [--fuzz]
#   --fuzz  also installs clang-14 and libFuzzer for the fuzz targets (scripts/fuzz.sh)
set -euo pipefail
cd "$(dirname "$0")/.."

install=1
fuzz=0
jobs=$(nproc)
while [ $# -gt 0 ]; do
  case "$1" in
    --no-install) install=0 ;;
    --jobs) jobs="$2"; shift ;;
    --fuzz) fuzz=1 ;;
    *) echo "setup.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done

packages=(
  build-essential cmake pkg-config
  libgtest-dev libbenchmark-dev
  libopencv-dev libopencv-contrib-dev
  libeigen3-dev libsqlite3-dev libcpp-httplib-dev libssl-dev nlohmann-json3-dev libcli11-dev
  libfmt-dev libspdlog-dev libpng-dev libjpeg-dev libzstd-dev libfaiss-dev libhdf5-dev
  libtesseract-dev tesseract-ocr-eng fonts-dejavu-core fonts-dejavu-extra wbritish chromium
  colmap darknet
  pybind11-dev python3-dev python3-numpy python3-pytest python3-opencv python3-h5py
)
# Only for the fuzz targets (fuzz/, built by scripts/fuzz.sh with -DOBSCURA_FUZZ=ON); the
# libFuzzer runtime clang links with -fsanitize=fuzzer comes in libclang-rt-14-dev.
fuzz_packages=(clang-14 libclang-rt-14-dev libomp-14-dev)
[ "$fuzz" = 1 ] && packages+=("${fuzz_packages[@]}")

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
