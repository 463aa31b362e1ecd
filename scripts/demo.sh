#!/usr/bin/env bash
# Quick start 1: set up, then mesh the bundled default input (the built-in
# 'nested' phantom: three nested spheres) and check the result.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
mkdir -p out
build/bin/hord phantom nested -o out/nested.nii.gz
build/bin/hord mesh out/nested.nii.gz -o out/nested.vtu --angle 15 --hausdorff 1 --report out/nested.json
build/bin/hord check out/nested.nii.gz out/nested.vtu --angle 15 --hausdorff 1 --plot out/nested-angles.svg
echo "mesh: out/nested.vtu (open in ParaView over out/nested.nii.gz), report: out/nested.json"
