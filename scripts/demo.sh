#!/usr/bin/env bash
# Quick start 1: set up, then run hord on the bundled default input (the
# built-in 'nested' phantom: three nested spheres) and check the result.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
mkdir -p out
build/bin/hord phantom nested -o out/nested.nii.gz
build/bin/hord info out/nested.nii.gz
