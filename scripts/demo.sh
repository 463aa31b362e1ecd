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
# The same from Python (the README's example; scripts/setup.sh made `import hord` work).
/usr/bin/python3 python/examples/quick_start.py
# 2D: the paper's Fig. 2 brain slice at its setting (19.47°, H = 2).
build/bin/hord phantom brain -o out/brain.nii.gz
build/bin/hord mesh out/brain.nii.gz -o out/brain.vtu --angle 19.47 --hausdorff 2 --report out/brain.json
echo "meshes: out/nested.vtu (and out/nested-py.vtu, labels 1 and 2) over out/nested.nii.gz, out/brain.vtu over out/brain.nii.gz (ParaView), their tagged boundary facets in out/*_facets.vtu; reports: out/*.json"
