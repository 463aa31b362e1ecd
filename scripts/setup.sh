#!/usr/bin/env bash
# Installs the Debian 12 packages hord needs (only those missing), then
# configures and builds it in ./build (Release), including the Python module,
# and makes `import hord` work for /usr/bin/python3 (a .pth file in the user's
# site-packages pointing at build/python).
#   scripts/setup.sh           build dependencies only
#   scripts/setup.sh --tests   also what the tests need (real readers, real data)
set -euo pipefail
cd "$(dirname "$0")/.."

build_pkgs=(g++ cmake ninja-build pkg-config zlib1g-dev libinsighttoolkit5-dev libtbb-dev libcli11-dev
            nlohmann-json3-dev libfmt-dev libgtest-dev libgmock-dev libbenchmark-dev libhdf5-dev
            python3 python3-dev python3-numpy python3-meshio pybind11-dev)
# xvfb: bench/render_3d.py renders with VTK without a display.
test_pkgs=(python3-gmsh python3-vtk9 python3-h5py python3-dolfinx python3-pytest mricron-data libcgal-demo libcgal-dev xvfb)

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

# `import hord` for Debian's python3 (its pip is externally managed, PEP 668):
# the user site-packages gets a .pth naming build/python.
if [[ -f build/python/hord/__init__.py ]]; then
  site=$(/usr/bin/python3 -m site --user-site)
  if mkdir -p "$site" 2>/dev/null && echo "$(pwd)/build/python" >"$site/hord.pth"; then
    echo "setup: import hord works for /usr/bin/python3 ($site/hord.pth -> $(pwd)/build/python)"
  else
    echo "setup: could not write $site/hord.pth; use PYTHONPATH=$(pwd)/build/python" >&2
  fi
fi
