#!/usr/bin/env bash
# The 2D figure of docs/mesh-2d.md: the brain-slice phantom (128x128, a
# tumour, ventricles) meshed at the paper's Fig. 2 setting (19.47°, H = 2),
# the filled quadtree mesh (Fig. 2g) next to the decimated one (Fig. 2h).
#   bench/figure_2d.sh [OUT.png]      (default docs/brain-2d.png)
# Needs a build (HORD_BUILD, default build) and /usr/bin/python3 with
# python3-vtk9 (for the PNG).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-docs/brain-2d.png}
BUILD=${HORD_BUILD:-build}
W=$(mktemp -d -t hord-fig.XXXXXX)
trap 'rm -rf "$W"' EXIT
"$BUILD/bin/hord" phantom brain -o "$W/brain.nii.gz"
"$BUILD/bin/hord" mesh "$W/brain.nii.gz" -o "$W/filled.vtu" --angle 19.47 --hausdorff 2 --no-decimate -q
"$BUILD/bin/hord" mesh "$W/brain.nii.gz" -o "$W/decimated.vtu" --angle 19.47 --hausdorff 2 -q | tee "$W/summary.txt"
"$BUILD/tests/hord_testtool" render-2d "$W/fig.ppm" "$W/filled.vtu" "$W/decimated.vtu" --scale 5
/usr/bin/python3 - "$W/fig.ppm" "$OUT" <<'PY'
import sys, vtk
r = vtk.vtkPNMReader(); r.SetFileName(sys.argv[1]); r.Update()
f = vtk.vtkImageFlip(); f.SetInputConnection(r.GetOutputPort()); f.SetFilteredAxis(1); f.Update()
w = vtk.vtkPNGWriter(); w.SetFileName(sys.argv[2]); w.SetInputConnection(f.GetOutputPort()); w.Write()
PY
echo "wrote $OUT"
