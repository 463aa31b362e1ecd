#!/usr/bin/env bash
# Calibrates the memory model of `hord mesh` (src/pipeline/memory_estimate.hpp):
# meshes phantoms of several sizes (and, when asked, aal and any other label
# images, at the same default settings), reads the measured peak (peak_rss_kb)
# and the model's inputs (voxels, boundary voxels, labels) from each --report,
# and fits
#   peak = base + per_voxel * N + per_boundary * B
# as the tightest upper bound: the constants (all >= 0) that minimise the
# largest estimate/peak subject to no estimate below its peak (a linear
# program). A least-squares fit is printed too; it under-estimates some cases,
# which a guard must not. Prints both fits, the current constants' ratios and
# a table for docs/fuzzing.md.
#   scripts/calibrate_memory.sh [--aal] [--2d] [--thread-term] [--tight] [IMAGE...]
# The fit is over every case run: the real images are where the guard
# matters, the phantoms keep small images covered. --thread-term meshes the
# real images again with --threads 1; the other threads' cost, fitted as
# per_voxel_thread * N + per_boundary_thread * B per thread, is taken off
# each peak before the fit. --tight meshes them again at --hausdorff 0.5
# (finer surfaces: liver's peak is 13 % above the default's).
# Needs python3-scipy.
# Uses build/bin/hord (Release); runs one mesh at a time.
set -euo pipefail
cd "$(dirname "$0")/.."
hord=build/bin/hord
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cases3=("ball 32" "ball 64" "voronoi 32" "voronoi 64" "voronoi 96" "nested 96" "pinches 48" "torus 64")
cases2=("brain 256" "brain 1024" "letters 512" "voronoi2d 1024" "voronoi2d 2048")
aal=0; two=0; thread_term=0; tight=0; images=()
for a in "$@"; do
  case $a in
    --aal) aal=1 ;;
    --thread-term) thread_term=1 ;;
    --tight) tight=1 ;;
    --2d) two=1 ;;
    -*) echo "unknown option $a" >&2; exit 2 ;;
    *) images+=("$a") ;;
  esac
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
      m["labels"], r["peak_rss_kb"], m["bytes"], round(r.get("seconds_total", 0), 1), m["threads"]]))
PY
}
for c in "${cases[@]}"; do
  read -r name size <<<"$c"
  "$hord" phantom "$name" --size "$size" -o "$tmp/img.nii.gz"
  run_case "$name $size" "$tmp/img.nii.gz"
done
((aal)) && images=(/usr/share/mricron/templates/aal.nii.gz "${images[@]}")
for img in "${images[@]}"; do
  run_case "$(basename "$img")" "$img"
  if ((thread_term)); then run_case "$(basename "$img")" "$img" --threads 1; fi
  if ((tight)); then run_case "$(basename "$img")" "$img" --hausdorff 0.5; fi
done
cp "$rows" "${CALIBRATE_ROWS:-/dev/null}" 2>/dev/null || true  # CALIBRATE_ROWS=FILE keeps the measurements
/usr/bin/python3 - "$rows" <<'PY'
import sys
import numpy as np
from scipy.optimize import linprog


def tightest(A, y):
    """Constants c >= 0 minimising the largest (A c) / y subject to A c >= y."""
    n = A.shape[1]
    ub_rows, ub = [], []
    for a, v in zip(A, y):
        ub_rows.append(list(-a) + [0.0]); ub.append(-v)
        ub_rows.append(list(a) + [-v]); ub.append(0.0)
    lp = linprog([0] * n + [1], A_ub=np.array(ub_rows), b_ub=np.array(ub), bounds=[(0, None)] * (n + 1))
    if lp.status != 0:
        sys.exit(f"the linear program failed: {lp.message}")
    return lp.x[:n]


rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])]
N = np.array([float(r[1]) for r in rows]); B = np.array([float(r[2]) for r in rows])
peak = np.array([float(r[4]) * 1024 for r in rows]); est = np.array([float(r[5]) for r in rows])
T = np.array([float(r[7]) for r in rows])
# Each other thread's cost, per_voxel_thread * N + per_boundary_thread * B:
# the tightest upper bound of the differences between each --threads 1 run
# and the same image's run on every core.
pairs = []
for i, r in enumerate(rows):
    if not r[0].endswith("--threads 1"):
        continue
    base_name = r[0][: -len(" --threads 1")]
    for j, q in enumerate(rows):
        if q[0] == base_name and T[j] > 1:
            d = (peak[j] - peak[i]) / (T[j] - 1)
            print(f"{base_name}: {T[j]:.0f} threads {peak[j]/1e6:.0f} MB, 1 thread {peak[i]/1e6:.0f} MB: {d/1e6:.1f} MB per other thread")
            if d > 0:
                pairs.append((N[i], B[i], d))
tv = tb = 0.0
if pairs:
    tv, tb = tightest(np.array([[n, b] for n, b, _ in pairs]), np.array([d for _, _, d in pairs]))
    print(f"per other thread: per_voxel_thread {tv:.2f} B, per_boundary_thread {tb:.1f} B (taken off the peaks below)")
threads = (T - 1) * (tv * N + tb * B)
A = np.stack([np.ones_like(N), N, B], axis=1)
coef, *_ = np.linalg.lstsq(A, peak - threads, rcond=None)
fit = A @ coef + threads
print("| case | voxels N | boundary B | labels | peak MB | estimate MB | estimate/peak | seconds |")
print("|---|---:|---:|---:|---:|---:|---:|---:|")
for r, p, e in zip(rows, peak, est):
    print(f"| {r[0]} | {int(r[1])} | {int(r[2])} | {r[3]} | {p/1e6:.0f} | {e/1e6:.0f} | {e/p:.2f} | {r[6]} |")
print(f"least squares: base {coef[0]/1e6:.1f} MB, per_voxel {coef[1]:.2f} B, per_boundary {coef[2]:.0f} B")
print(f"  fit/peak: min {min(fit/peak):.2f} max {max(fit/peak):.2f}")
c = tightest(A, peak - threads)
bound = A @ c + threads
print(f"tightest upper bound: base {c[0]/1e6:.1f} MB, per_voxel {c[1]:.2f} B, per_boundary {c[2]:.0f} B")
print(f"  bound/peak: min {min(bound/peak):.2f} max {max(bound/peak):.2f}; per case: " +
      ", ".join(f"{r[0]} {b/p:.2f}" for r, b, p in zip(rows, bound, peak)))
print(f"current constants: estimate/peak min {min(est/peak):.2f} (must stay >= 1), max {max(est/peak):.2f}")
PY
