#!/usr/bin/env bash
# Installs the Debian 12 packages hord needs (only those missing), then
# configures and builds it in ./build (Release).
#   scripts/setup.sh           build dependencies only
#   scripts/setup.sh --tests   also what the tests need (real readers, real data)
set -euo pipefail
cd "$(dirname "$0")/.."

build_pkgs=(g++ cmake ninja-build pkg-config zlib1g-dev libinsighttoolkit5-dev libtbb-dev libcli11-dev
            nlohmann-json3-dev libfmt-dev libgtest-dev libgmock-dev libbenchmark-dev libhdf5-dev)
test_pkgs=(python3 python3-numpy python3-meshio python3-gmsh python3-vtk9 python3-h5py python3-dolfinx mricron-data
           libcgal-demo libcgal-dev)

pkgs=("${build_pkgs[@]}")
[[ "${1:-}" == "--tests" ]] && pkgs+=("${test_pkgs[@]}")

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
