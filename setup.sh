#!/usr/bin/env bash
# skyrelay set-up for a fresh Debian 12 (bookworm) machine.
#
# Installs every Debian package the project needs, configures and builds it.
# Idempotent: a second run skips packages that are already installed and
# only rebuilds what changed.
#
# Environment:
#   SKYRELAY_BUILD_DIR   build directory (default: build)
#   SKYRELAY_BUILD_TYPE  CMake build type (default: Release)
#   SKYRELAY_NO_INSTALL  set to 1 to skip the package step
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")"

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build pkg-config git clang libclang-rt-14-dev
  # engine
  libembree-dev libtbb-dev
  libgdal-dev gdal-bin python3-gdal libproj-dev
  libcgal-dev libgmp-dev libmpfr-dev
  # MPI (`mpirun -np N skyrelay coverage batch | csfub precompute`)
  libopenmpi-dev openmpi-bin
  libeigen3-dev libssl-dev
  libopencv-dev
  libhdf5-dev
  # learning
  libtorch-dev libopenblas0-pthread
  # learning checks: PyTorch as the reference for the CQL loss and gradients (1.13, as libtorch-dev)
  python3-torch
  # apps, config, logging
  libcli11-dev libspdlog-dev libfmt-dev libtomlplusplus-dev nlohmann-json3-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # figures and dataset checks
  python3-matplotlib python3-h5py python3-numpy
)

if [[ "${SKYRELAY_NO_INSTALL:-0}" != "1" ]]; then
  missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    SUDO=""
    [[ $(id -u) -ne 0 ]] && SUDO="sudo"
    echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  else
    echo "setup: all ${#PACKAGES[@]} Debian packages already installed"
  fi
fi

BUILD_DIR="${SKYRELAY_BUILD_DIR:-build}"
BUILD_TYPE="${SKYRELAY_BUILD_TYPE:-Release}"
if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE"
fi
cmake --build "$BUILD_DIR" --parallel "$(nproc)"
