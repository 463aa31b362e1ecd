#!/usr/bin/env bash
# hord against CGAL Mesh_3 on the same machine, in one go (docs/benchmark.md).
#
#   bench/run_benchmark.sh [RESULTS.md]      (default docs/benchmark-results.md)
#
# Images: the aal atlas (/usr/share/mricron/templates/aal.nii.gz, package
# mricron-data) and CGAL's liver (data/images/liver.inr.gz from
# /usr/share/doc/libcgal-dev/data.tar.gz). For each:
#   hord mesh IMAGE -o OUT.vtu --angle A --hausdorff H --report R.json   H = 1, 2; A = 15 (BENCH_ANGLES)
#   cgal_mesh3 IMAGE.inr OUT.mesh --facet-distance D --facet-size 3 --cell-size 3   D = 0.5, 1
# (sizes in voxels of the smallest spacing; aal is converted to INR first by
# bench/to_inr, not timed), each timed with /usr/bin/time -f '%e %M'; then
#   hord check IMAGE MESH --json C.json
# on every mesh, against the original IMAGE. Prints one markdown table and
# writes it, with the machine, the date and the exact commands, to RESULTS.md.
#
# Environment: BENCH_ANGLES (default "15") lists hord's angle bounds, e.g.
# BENCH_ANGLES="10 15 19.47" for the whole matrix. HORD_BUILD (default build) is the build directory holding
# bin/hord, bin/to_inr and bin/cgal_mesh3; missing ones are built with cmake.
# BENCH_KEEP=DIR keeps the meshes, reports and logs in DIR (default: a
# temporary directory, removed at the end). BENCH_AAL and BENCH_LIVER replace
# the two images (for a quick test of the script on small phantoms; the liver
# stand-in must be INR). Run from anywhere; paths are
# relative to the repository root. Needs scripts/setup.sh --tests (for the
# data and libcgal-dev).
set -uo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

RESULTS=${1:-docs/benchmark-results.md}
ANGLES=${BENCH_ANGLES:-15}  # hord's --angle values (the issue's matrix: "10 15 19.47")
BUILD=${HORD_BUILD:-build}
AAL=${BENCH_AAL:-/usr/share/mricron/templates/aal.nii.gz}
CGAL_DATA=/usr/share/doc/libcgal-dev/data.tar.gz
PY=/usr/bin/python3
TIME=/usr/bin/time

die() { echo "run_benchmark: $*" >&2; exit 2; }
[[ -x $TIME ]] || die "$TIME is missing (apt-get install time)"
[[ -x $PY ]] || die "$PY is missing"
[[ -f $AAL ]] || die "$AAL is missing (scripts/setup.sh --tests installs mricron-data)"
[[ -f $CGAL_DATA ]] || die "$CGAL_DATA is missing (scripts/setup.sh --tests installs libcgal-dev)"

# --- binaries ----------------------------------------------------------------
HORD=$BUILD/bin/hord
TO_INR=$BUILD/bin/to_inr
CGAL_MESH3=$BUILD/bin/cgal_mesh3
if [[ ! -x $HORD || ! -x $TO_INR || ! -x $CGAL_MESH3 ]]; then
  echo "run_benchmark: building hord, to_inr and cgal_mesh3 in $BUILD" >&2
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null || die "cmake configure failed"
  cmake --build "$BUILD" -j"$(nproc)" --target hord_cli to_inr || die "build failed"
  cmake --build "$BUILD" -j"$(nproc)" --target cgal_mesh3 || die "cgal_mesh3 not built (is libcgal-dev installed?)"
fi

# --- work directory ------------------------------------------------------------
if [[ -n ${BENCH_KEEP:-} ]]; then
  WORK=$BENCH_KEEP
  mkdir -p "$WORK"
else
  WORK=$(mktemp -d -t hord-bench.XXXXXX)
  trap 'rm -rf "$WORK"' EXIT
fi
WORK=$(cd "$WORK" && pwd)
if [[ -n ${BENCH_LIVER:-} ]]; then
  LIVER=$BENCH_LIVER
else
  tar -xzf "$CGAL_DATA" -C "$WORK" data/images/liver.inr.gz || die "cannot extract liver.inr.gz from $CGAL_DATA"
  LIVER=$WORK/data/images/liver.inr.gz
fi

RUNS=$WORK/runs.tsv      # one line per mesh: tool image params mesher_status mesh time_file mesher_json check_json check_status
COMMANDS=$WORK/commands.txt
: >"$RUNS"
: >"$COMMANDS"

# run LOG CMD...: logs the command (repo-relative where possible), runs it with
# stdout/stderr into LOG; returns its status.
run() {
  local log=$1
  shift
  local shown="$*"
  shown=${shown//$WORK\//\$WORK\/}
  shown=${shown//$ROOT\//}
  echo "$shown" >>"$COMMANDS"
  echo "+ $shown" >&2
  "$@" >"$log" 2>&1
}

# timed NAME CMD...: like run, timed by /usr/bin/time into $WORK/NAME.time.
timed() {
  local name=$1
  shift
  local shown="$TIME -f '%e %M' $*"
  shown=${shown//$WORK\//\$WORK\/}
  shown=${shown//$ROOT\//}
  echo "$shown" >>"$COMMANDS"
  echo "+ $shown" >&2
  cut -d' ' -f1 /proc/loadavg >"$WORK/$name.load"  # other work on the machine skews timings
  "$TIME" -f '%e %M' -o "$WORK/$name.time" "$@" >"$WORK/$name.log" 2>&1
  local st=$?
  cut -d' ' -f1 /proc/loadavg >>"$WORK/$name.load"
  return $st
}

check() {  # check NAME IMAGE MESH -> status
  run "$WORK/$1.check.log" "$HORD" check "$2" "$3" --json "$WORK/$1.check.json"
}

bench_image() {  # bench_image KEY IMAGE CGAL_INPUT
  local key=$1 image=$2 cgal_in=$3 h d a name st cst
  for a in $ANGLES; do
  for h in 1 2; do
    name=$key-hord-a$a-h$h
    timed "$name" "$HORD" mesh "$image" -o "$WORK/$name.vtu" --angle "$a" --hausdorff "$h" --report "$WORK/$name.report.json"
    st=$?
    cst=-
    if [[ -f $WORK/$name.vtu ]]; then check "$name" "$image" "$WORK/$name.vtu"; cst=$?; fi
    printf 'hord\t%s\t--angle %s --hausdorff %s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$key" "$a" "$h" "$st" "$name.vtu" \
      "$name.time" "$name.report.json" "$name.check.json" "$cst" >>"$RUNS"
  done
  done
  for d in 0.5 1; do
    name=$key-cgal-d$d
    timed "$name" "$CGAL_MESH3" "$cgal_in" "$WORK/$name.mesh" --facet-distance "$d" --facet-size 3 --cell-size 3
    st=$?
    # cgal_mesh3 prints its JSON line on stdout (the log also holds stderr).
    grep '^{' "$WORK/$name.log" | tail -n 1 >"$WORK/$name.report.json"
    cst=-
    if [[ $st -eq 0 && -f $WORK/$name.mesh ]]; then check "$name" "$image" "$WORK/$name.mesh"; cst=$?; fi
    printf 'CGAL Mesh_3\t%s\tfacet_distance %s, facet_size 3, cell_size 3\t%s\t%s\t%s\t%s\t%s\t%s\n' "$key" "$d" "$st" \
      "$name.mesh" "$name.time" "$name.report.json" "$name.check.json" "$cst" >>"$RUNS"
  done
}

echo "# aal: CGAL reads INR only; convert (not timed)" >>"$COMMANDS"
run "$WORK/to_inr.log" "$TO_INR" "$AAL" "$WORK/aal.inr.gz" || die "to_inr failed: $(cat "$WORK/to_inr.log")"
bench_image aal "$AAL" "$WORK/aal.inr.gz"
echo "# liver: extracted from $CGAL_DATA into \$WORK/data/images" >>"$COMMANDS"
bench_image liver "$LIVER" "$LIVER"

# --- table ---------------------------------------------------------------------
CPU=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')
RAM=$(awk '/MemTotal/ {printf "%.1f GiB", $2/1048576}' /proc/meminfo)
OS=$( (. /etc/os-release 2>/dev/null && echo "$PRETTY_NAME") || uname -s)
REV=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
[[ -n $(git status --porcelain 2>/dev/null) ]] && REV="$REV (with uncommitted changes)"
CGALV=$(dpkg-query -W -f='${Version}' libcgal-dev 2>/dev/null || echo unknown)

TABLE=$WORK/table.md
"$PY" - "$WORK" "$RUNS" >"$TABLE" <<'EOF'
import json, os, sys
work, runs = sys.argv[1], sys.argv[2]

def load(name):
    p = os.path.join(work, name)
    try:
        with open(p) as f:
            return json.load(f)
    except Exception:
        return None

def fmt_h(h):
    if h and h.get("infinite"):
        return "∞ (a material is missing)"
    if not h or not h.get("defined", True) or h.get("hi_voxels") is None:
        return "n/a"
    return f"{h['hi_voxels']:.2f}"

rows, notes = [], []
for line in open(runs):
    tool, image, params, st, mesh, tfile, mjson, cjson, cst = line.rstrip("\n").split("\t")
    wall = mem = "n/a"
    try:
        e, m = open(os.path.join(work, tfile)).read().split()[-2:]
        wall, mem = f"{float(e):.1f}", f"{float(m) / 1024:.0f}"
    except Exception:
        pass
    c = load(cjson) if cst != "-" else None
    if c is None:
        why = f"mesher exit {st}" if st != "0" else "check failed"
        rows.append([tool, image, params, wall, mem, "–", "–", "–", "–", f"**failed** ({why})"])
        continue
    tets = c["validity"]["cells"]
    q = c["quality"]["min_angle"]
    fid = c.get("fidelity") or {}
    topo = c.get("topology") or {}
    if topo.get("match"):
        t = "match"
    else:
        t = f"{len(topo.get('mismatches', []))} mismatches"
    if not c["validity"].get("valid", True):
        t += ", INVALID mesh"
    if st != "0":
        t += f" (mesher exit {st})"
    rows.append([tool, image, params, wall, mem, f"{tets:,}", f"{q:.2f}",
                 fmt_h(fid.get("h_mesh_image")), fmt_h(fid.get("h_image_mesh")), t])
    r = load(mjson) or {}
    try:
        la = open(os.path.join(work, tfile[:-len(".time")] + ".load")).read().split()
        load_txt = f"; 1-min load average {la[0]} before, {la[1]} after"
    except Exception:
        load_txt = ""
    if tool == "hord":
        secs = r.get("seconds") or {}
        if isinstance(secs, dict):
            parts = ", ".join(f"{k} {v:.1f}" for k, v in secs.items() if isinstance(v, (int, float)))
        elif isinstance(secs, list):
            parts = ", ".join(f"{k} {v:.1f}" for k, v in secs)
        else:
            parts = "?"
        notes.append(f"- hord, {image}, {params}: stages (s): {parts}{load_txt}")
    else:
        if "seconds" in r:
            notes.append(f"- CGAL, {image}, {params}: make_mesh_3 {r['seconds']:.1f} s{load_txt}")
        else:
            notes.append(f"- CGAL, {image}, {params}: no JSON line from cgal_mesh3{load_txt}")

hdr = ["tool", "image", "parameters", "wall time (s)", "peak memory (MB)", "tetrahedra",
       "min dihedral (°)", "h(M,I) ≤ (voxels)", "h(I,M) ≤ (voxels)", "topology"]
print("| " + " | ".join(hdr) + " |")
print("|" + "|".join("---" for _ in hdr) + "|")
for r in rows:
    print("| " + " | ".join(r) + " |")
print()
print("Time inside the wall time, and the 1-min load average of the machine before and after each run (other work running at the same time inflates the wall times):")
print()
print("\n".join(notes))
EOF
[[ -s $TABLE ]] || die "could not build the table (see $WORK)"

cat "$TABLE"

mkdir -p "$(dirname "$RESULTS")"
{
  echo "# hord vs CGAL Mesh_3: measured results"
  echo
  echo "Generated by \`bench/run_benchmark.sh\` on $(date -u '+%Y-%m-%d %H:%M UTC')."
  echo
  echo "- machine: $(nproc) cores (nproc), $CPU, $RAM RAM, $OS"
  echo "- hord: $REV; CGAL: libcgal-dev $CGALV (sequential make_mesh_3, perturb + exude)"
  echo "- wall time and peak memory: \`/usr/bin/time -f '%e %M'\` of the whole process (reading, meshing, writing; for hord also its built-in verification)"
  echo "- tetrahedra, min dihedral, h(M,I), h(I,M) (worst over materials, certified upper bounds in voxels of the smallest spacing) and topology: \`hord check IMAGE MESH --json\` against the original image"
  echo
  cat "$TABLE"
  echo
  echo "Commands (\$WORK is the scratch directory):"
  echo
  echo '```sh'
  cat "$COMMANDS"
  echo '```'
} >"$RESULTS"
echo "run_benchmark: wrote $RESULTS" >&2
