#!/usr/bin/env bash
# Calibrates the memory model of `hord mesh` (src/pipeline/memory_estimate.hpp):
# meshes phantoms of several sizes (and aal with --no-decimate when asked),
# reads the measured peak (peak_rss_kb) and the model's inputs (voxels,
# boundary voxels, labels) from each --report, fits
#   peak = base + per_voxel * N + per_boundary * B
# by least squares, and prints the fit, the worst under-estimate of the
# current constants, and a table for docs/fuzzing.md.
#   scripts/calibrate_memory.sh [--aal] [--2d]
# Uses build/bin/hord (Release); runs one mesh at a time.
set -euo pipefail
cd "$(dirname "$0")/.."
hord=build/bin/hord
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cases3=("ball 32" "ball 64" "voronoi 32" "voronoi 64" "voronoi 96" "nested 96" "pinches 48" "torus 64")
cases2=("brain 256" "brain 1024" "letters 512" "voronoi2d 1024" "voronoi2d 2048")
aal=0; two=0
for a in "$@"; do
  case $a in --aal) aal=1 ;; --2d) two=1 ;; *) echo "unknown option $a" >&2; exit 2 ;; esac
done
cases=("${cases3[@]}")
((two)) && cases=("${cases2[@]}")
rows="$tmp/rows.tsv"
run_case() {  # name image extra-args...
  local name=$1 img=$2; shift 2
  "$hord" mesh "$img" -o "$tmp/out.vtu" -q --no-memory-check --report "$tmp/r.json" "$@" >/dev/null
  /usr/bin/python3 - "$tmp/r.json" "$name" "$*" >>"$rows" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
m = r["memory_estimate"]
print("\t".join(str(x) for x in [sys.argv[2] + (" " + sys.argv[3] if sys.argv[3] else ""), m["voxels"], m["boundary_voxels"],
      m["labels"], r["peak_rss_kb"], m["bytes"], round(r.get("seconds_total", 0), 1)]))
PY
}
for c in "${cases[@]}"; do
  read -r name size <<<"$c"
  "$hord" phantom "$name" --size "$size" -o "$tmp/img.nii.gz"
  run_case "$name $size" "$tmp/img.nii.gz"
done
if ((aal)); then
  run_case "aal --no-decimate" /usr/share/mricron/templates/aal.nii.gz --no-decimate
fi
/usr/bin/python3 - "$rows" <<'PY'
import sys
import numpy as np
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])]
N = np.array([float(r[1]) for r in rows]); B = np.array([float(r[2]) for r in rows])
peak = np.array([float(r[4]) * 1024 for r in rows]); est = np.array([float(r[5]) for r in rows])
A = np.stack([np.ones_like(N), N, B], axis=1)
coef, *_ = np.linalg.lstsq(A, peak, rcond=None)
fit = A @ coef
print("| case | voxels N | boundary B | labels | peak MB | estimate MB | estimate/peak | seconds |")
print("|---|---:|---:|---:|---:|---:|---:|---:|")
for r, p, e in zip(rows, peak, est):
    print(f"| {r[0]} | {int(r[1])} | {int(r[2])} | {r[3]} | {p/1e6:.0f} | {e/1e6:.0f} | {e/p:.2f} | {r[6]} |")
print(f"least squares: base {coef[0]/1e6:.1f} MB, per_voxel {coef[1]:.2f} B, per_boundary {coef[2]:.0f} B")
print(f"fit/peak: min {min(fit/peak):.2f} max {max(fit/peak):.2f}")
print(f"current constants: estimate/peak min {min(est/peak):.2f} (must stay >= 1), max {max(est/peak):.2f}")
PY
