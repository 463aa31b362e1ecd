#!/usr/bin/env bash
# hord against CGAL Mesh_3 on the same machine, in one go.
#
#   bench/run_benchmark.sh [RESULTS.md]      (default docs/benchmark-results.md)
#
# Images: the aal atlas (/usr/share/mricron/templates/aal.nii.gz, package
# mricron-data) and CGAL's liver (data/images/liver.inr.gz from
# /usr/share/doc/libcgal-dev/data.tar.gz). For each:
#   hord mesh IMAGE -o OUT.vtu --angle A --hausdorff H --report R.json
#       A = 10, 15, 19.47 (BENCH_ANGLES), H = 1, 2 (BENCH_HAUSDORFF)
#   cgal_mesh3 IMAGE.inr OUT.mesh --facet-distance D --facet-size 3 --cell-size 3 --threads T
#       D = 0.5, 1 (BENCH_CGAL_DISTANCES), T = 1, 2 (BENCH_CGAL_THREADS; 1 is the
#       sequential make_mesh_3, 2 CGAL's parallel Mesh_3 on TBB)
# (sizes in voxels of the smallest spacing; aal is converted to INR first by
# bench/to_inr, not timed), each timed with /usr/bin/time; then
#   hord check IMAGE MESH --json C.json
# on every mesh, against the original IMAGE (its native voxels, hord check's
# default).
#
# Per image, hord's wall time and peak memory are divided by those of the
# fastest CGAL run at facet_distance 0.5 (the issue's reference: CGAL 5.5
# make_mesh_3, facet_distance 0.5 voxel, facet_size = cell_size = 3 voxels,
# perturb + exude), for every hord setting.
#
# Scale row: aal upsampled BENCH_UPSAMPLE (2) times per axis by nearest
# neighbour (hord_testtool crop --upsample: 362x434x362, 57 M voxels, same
# world box), meshed by hord at --angle 15 --hausdorff 2 (in voxels of the
# upsampled image); its wall time is divided by hord's on aal at the same
# setting (the issue wants at most 2). CGAL also meshes it at facet_distance
# 0.5 (in voxels of the upsampled image) at each of BENCH_CGAL_THREADS, in the
# full run only: sequential, that took 229 s and 1.7 GB (3.3 M tetrahedra)
# on the project's 2-core machine (2026-12-15, load average 3.5-6 from other
# work). BENCH_SCALE=0 skips the row, BENCH_SCALE_CGAL=0/1 skips/forces CGAL
# on it.
#
# Prints the tables and writes them, with the machine, the date, the load
# average around every run and the exact commands, to RESULTS.md.
#
# Environment:
#   BENCH_QUICK=1          only the acceptance settings (hord --angle 15 at H = 1
#                          and 2), CGAL at facet_distance 0.5 only, on both
#                          images, plus the scale row without CGAL: for
#                          iterating on speed.
#   BENCH_ANGLES           hord's --angle values (default "10 15 19.47"; quick: "15")
#   BENCH_HAUSDORFF        hord's --hausdorff values (default "1 2")
#   BENCH_CGAL_DISTANCES   CGAL's facet_distance values (default "0.5 1"; quick:
#                          "0.5"; empty: no CGAL runs, no ratios)
#   BENCH_CGAL_THREADS     CGAL's thread counts (default "1 2")
#   BENCH_SCALE, BENCH_SCALE_CGAL, BENCH_UPSAMPLE   the scale row, as above
#   BENCH_AAL, BENCH_LIVER replace the two images (e.g. crops made with
#                          hord_testtool crop, to test this script in minutes;
#                          the liver stand-in must be INR, as CGAL reads it)
#   HORD_BUILD             build directory (default build) for bin/hord,
#                          bin/to_inr, bin/cgal_mesh3 and tests/hord_testtool,
#                          which are built first (configured if needed)
#   BENCH_KEEP=DIR         keep the meshes, reports and logs in DIR (default: a
#                          temporary directory, removed at the end)
# Run from anywhere; paths are relative to the repository root. Needs
# scripts/setup.sh --tests (for the data and libcgal-dev).
set -uo pipefail
cd "$(dirname "$0")/.." || exit 2
ROOT=$(pwd)

RESULTS=${1:-docs/benchmark-results.md}
QUICK=${BENCH_QUICK:-0}
if [[ $QUICK == 1 ]]; then
  ANGLES=${BENCH_ANGLES:-15}
  CGAL_DISTANCES=${BENCH_CGAL_DISTANCES-0.5}
  SCALE_CGAL=${BENCH_SCALE_CGAL:-0}
else
  ANGLES=${BENCH_ANGLES:-10 15 19.47}
  CGAL_DISTANCES=${BENCH_CGAL_DISTANCES-0.5 1}
  SCALE_CGAL=${BENCH_SCALE_CGAL:-1}
fi
HAUSDORFF=${BENCH_HAUSDORFF:-1 2}
CGAL_THREADS=${BENCH_CGAL_THREADS:-1 2}
SCALE=${BENCH_SCALE:-1}
UPSAMPLE=${BENCH_UPSAMPLE:-2}
BUILD=${HORD_BUILD:-build}
AAL=${BENCH_AAL:-/usr/share/mricron/templates/aal.nii.gz}
CGAL_DATA=/usr/share/doc/libcgal-dev/data.tar.gz
PY=/usr/bin/python3
TIME=/usr/bin/time
TIME_FORMAT='%e %M %U %S'  # wall s, peak RSS kB, user s, system s

die() { echo "run_benchmark: $*" >&2; exit 2; }
[[ -x $TIME ]] || die "$TIME is missing (apt-get install time)"
[[ -x $PY ]] || die "$PY is missing"
[[ -f $AAL ]] || die "$AAL is missing (scripts/setup.sh --tests installs mricron-data)"
[[ -n ${BENCH_LIVER:-} && ! -f ${BENCH_LIVER:-} ]] && die "BENCH_LIVER=$BENCH_LIVER is missing"
[[ -n ${BENCH_LIVER:-} || -f $CGAL_DATA ]] || die "$CGAL_DATA is missing (scripts/setup.sh --tests installs libcgal-dev)"
[[ $UPSAMPLE =~ ^[1-9][0-9]*$ ]] || die "BENCH_UPSAMPLE=$UPSAMPLE: expected a positive integer"
for a in $ANGLES $HAUSDORFF $CGAL_DISTANCES; do
  [[ $a =~ ^[0-9]+(\.[0-9]+)?$ ]] || die "'$a' (BENCH_ANGLES, BENCH_HAUSDORFF or BENCH_CGAL_DISTANCES) is not a number"
done
for t in $CGAL_THREADS; do [[ $t =~ ^[1-9][0-9]*$ ]] || die "BENCH_CGAL_THREADS: '$t' is not a thread count"; done

# --- binaries ----------------------------------------------------------------
# Always (re)built, so that they match the sources the report names (a no-op
# when up to date).
HORD=$BUILD/bin/hord
TO_INR=$BUILD/bin/to_inr
CGAL_MESH3=$BUILD/bin/cgal_mesh3
TESTTOOL=$BUILD/tests/hord_testtool
targets=(hord_cli to_inr)
[[ $SCALE == 1 ]] && targets+=(hord_testtool)
if [[ ! -f $BUILD/CMakeCache.txt ]]; then
  echo "run_benchmark: configuring $BUILD (Release)" >&2
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null || die "cmake configure failed"
fi
echo "run_benchmark: building ${targets[*]} cgal_mesh3 in $BUILD" >&2
cmake --build "$BUILD" -j"$(nproc)" --target "${targets[@]}" >"$BUILD/run_benchmark.build.log" 2>&1 ||
  die "build failed (see $BUILD/run_benchmark.build.log)"
cmake --build "$BUILD" -j"$(nproc)" --target cgal_mesh3 >>"$BUILD/run_benchmark.build.log" 2>&1 ||
  die "cgal_mesh3 not built (is libcgal-dev installed? see $BUILD/run_benchmark.build.log)"
for b in "$HORD" "$TO_INR" "$CGAL_MESH3"; do [[ -x $b ]] || die "$b is missing after the build"; done
[[ $SCALE == 1 && ! -x $TESTTOOL ]] && die "$TESTTOOL is missing after the build (configured with HORD_BUILD_TESTS=OFF? BENCH_SCALE=0 skips the scale row)"

# --- work directory ------------------------------------------------------------
if [[ -n ${BENCH_KEEP:-} ]]; then
  WORK=$BENCH_KEEP
  mkdir -p "$WORK"
else
  WORK=$(mktemp -d -t hord-bench.XXXXXX)
  trap 'rm -rf "$WORK"' EXIT
fi
WORK=$(cd "$WORK" && pwd)

# One line per mesh: tool image_key angle h facet_distance threads mesher_status
# name check_status (angle/h only for hord, facet_distance/threads only for CGAL).
RUNS=$WORK/runs.tsv
COMMANDS=$WORK/commands.txt
IMAGES=$WORK/images.tsv  # image_key, label shown, path, dims
: >"$RUNS"
: >"$COMMANDS"
: >"$IMAGES"

shown() {  # the command line as written in the report: $WORK/ and the repository root elided
  local s="$*"
  s=${s//$WORK\//\$WORK\/}
  s=${s//$ROOT\//}
  echo "$s"
}

# run LOG CMD...: logs the command, runs it with stdout/stderr into LOG;
# returns its status.
run() {
  local log=$1
  shift
  shown "$@" >>"$COMMANDS"
  echo "+ $(shown "$@")" >&2
  "$@" >"$log" 2>&1
}

# timed NAME CMD...: like run, timed by /usr/bin/time into $WORK/NAME.time,
# with the 1-min load average before and after in $WORK/NAME.load.
timed() {
  local name=$1
  shift
  shown "$TIME -f '$TIME_FORMAT' $*" >>"$COMMANDS"
  echo "+ $(shown "$TIME -f '$TIME_FORMAT' $*")" >&2
  cut -d' ' -f1 /proc/loadavg >"$WORK/$name.load"  # other work on the machine skews timings
  "$TIME" -f "$TIME_FORMAT" -o "$WORK/$name.time" "$@" >"$WORK/$name.log" 2>&1
  local st=$?
  cut -d' ' -f1 /proc/loadavg >>"$WORK/$name.load"
  return $st
}

check() {  # check NAME IMAGE MESH -> status
  run "$WORK/$1.check.log" "$HORD" check "$2" "$3" --json "$WORK/$1.check.json"
}

hord_run() {  # hord_run KEY IMAGE ANGLE H
  local key=$1 image=$2 a=$3 h=$4 name st cst=-
  name=$key-hord-a$a-h$h
  timed "$name" "$HORD" mesh "$image" -o "$WORK/$name.vtu" --angle "$a" --hausdorff "$h" --report "$WORK/$name.report.json"
  st=$?
  if [[ -f $WORK/$name.vtu ]]; then check "$name" "$image" "$WORK/$name.vtu"; cst=$?; fi
  printf 'hord\t%s\t%s\t%s\t-\t-\t%s\t%s\t%s\n' "$key" "$a" "$h" "$st" "$name" "$cst" >>"$RUNS"
}

cgal_run() {  # cgal_run KEY IMAGE CGAL_INPUT D THREADS
  local key=$1 image=$2 cgal_in=$3 d=$4 t=$5 name st cst=-
  name=$key-cgal-d$d-t$t
  timed "$name" "$CGAL_MESH3" "$cgal_in" "$WORK/$name.mesh" --facet-distance "$d" --facet-size 3 --cell-size 3 --threads "$t"
  st=$?
  # cgal_mesh3 prints its JSON line on stdout (the log also holds stderr).
  grep '^{' "$WORK/$name.log" | tail -n 1 >"$WORK/$name.report.json"
  if [[ $st -eq 0 && -f $WORK/$name.mesh ]]; then check "$name" "$image" "$WORK/$name.mesh"; cst=$?; fi
  printf 'CGAL Mesh_3\t%s\t-\t-\t%s\t%s\t%s\t%s\t%s\n' "$key" "$d" "$t" "$st" "$name" "$cst" >>"$RUNS"
}

bench_image() {  # bench_image KEY IMAGE CGAL_INPUT
  local key=$1 image=$2 cgal_in=$3 a h d t
  for a in $ANGLES; do
    for h in $HAUSDORFF; do hord_run "$key" "$image" "$a" "$h"; done
  done
  for d in $CGAL_DISTANCES; do
    for t in $CGAL_THREADS; do cgal_run "$key" "$image" "$cgal_in" "$d" "$t"; done
  done
}

image_dims() {  # from hord info: "181x217x181 voxels, spacing 1 1 1"
  "$HORD" info "$1" --no-topology 2>/dev/null |
    sed -n -e 's/^dimension: 3D, \([0-9]*\) x \([0-9]*\) x \([0-9]*\) voxels.*/\1x\2x\3 voxels/p' -e 's/^spacing: /spacing /p' |
    paste -sd, - | sed 's/,/, /g'
}

echo "# aal: CGAL reads INR only; convert (not timed)" >>"$COMMANDS"
run "$WORK/to_inr.log" "$TO_INR" "$AAL" "$WORK/aal.inr.gz" || die "to_inr failed: $(cat "$WORK/to_inr.log")"
printf 'aal\taal\t%s\t%s\n' "$(shown "$AAL")" "$(image_dims "$AAL")" >>"$IMAGES"
bench_image aal "$AAL" "$WORK/aal.inr.gz"

if [[ -n ${BENCH_LIVER:-} ]]; then
  LIVER=$BENCH_LIVER
else
  echo "# liver: extracted from $CGAL_DATA into \$WORK/data/images" >>"$COMMANDS"
  tar -xzf "$CGAL_DATA" -C "$WORK" data/images/liver.inr.gz || die "cannot extract liver.inr.gz from $CGAL_DATA"
  LIVER=$WORK/data/images/liver.inr.gz
fi
printf 'liver\tliver\t%s\t%s\n' "$(shown "$LIVER")" "$(image_dims "$LIVER")" >>"$IMAGES"
bench_image liver "$LIVER" "$LIVER"

if [[ $SCALE == 1 ]]; then
  key=aal-x$UPSAMPLE
  SCALED=$WORK/$key.nii
  echo "# scale row: aal upsampled ${UPSAMPLE}x per axis by nearest neighbour (not timed)" >>"$COMMANDS"
  run "$WORK/$key.crop.log" "$TESTTOOL" crop "$AAL" -o "$SCALED" --upsample "$UPSAMPLE" ||
    die "hord_testtool crop --upsample failed: $(cat "$WORK/$key.crop.log")"
  printf '%s\taal upsampled %sx\t%s\t%s\n' "$key" "$UPSAMPLE" "$(shown "$SCALED")" "$(image_dims "$SCALED")" >>"$IMAGES"
  hord_run "$key" "$SCALED" 15 2
  if [[ $SCALE_CGAL == 1 ]]; then
    run "$WORK/$key.to_inr.log" "$TO_INR" "$SCALED" "$WORK/$key.inr" || die "to_inr failed: $(cat "$WORK/$key.to_inr.log")"
    for t in $CGAL_THREADS; do cgal_run "$key" "$SCALED" "$WORK/$key.inr" 0.5 "$t"; done
  fi
fi

# --- tables --------------------------------------------------------------------
CPU=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')
RAM=$(awk '/MemTotal/ {printf "%.1f GiB", $2/1048576}' /proc/meminfo)
OS=$( (. /etc/os-release 2>/dev/null && echo "$PRETTY_NAME") || uname -s)
REV=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
[[ -n $(git status --porcelain 2>/dev/null) ]] && REV="$REV (with uncommitted changes)"
CGALV=$(dpkg-query -W -f='${Version}' libcgal-dev 2>/dev/null || echo unknown)

TABLE=$WORK/table.md
"$PY" "$ROOT/bench/benchmark_tables.py" "$WORK" "$RUNS" "$IMAGES" >"$TABLE" || die "could not build the tables (see $WORK)"
[[ -s $TABLE ]] || die "could not build the tables (see $WORK)"

cat "$TABLE"

mode="full matrix"
[[ $QUICK == 1 ]] && mode="BENCH_QUICK=1: the acceptance settings only"
mkdir -p "$(dirname "$RESULTS")"
tmp_results=$RESULTS.tmp.$$
{
  echo "# hord vs CGAL Mesh_3: measured results"
  echo
  echo "Generated by \`bench/run_benchmark.sh\` ($mode) on $(date -u '+%Y-%m-%d %H:%M UTC')."
  echo
  echo "- machine: $(nproc) cores (nproc), $CPU, $RAM RAM, $OS"
  echo "- hord: $REV, its default threads (all $(nproc) cores); CGAL: libcgal-dev $CGALV, make_mesh_3 with perturb + exude, sequential (1 thread) and parallel (Parallel_tag on TBB, 2 threads)"
  echo "- wall time, peak memory and CPU time (user + system): \`/usr/bin/time -f '$TIME_FORMAT'\` of the whole process (reading, meshing, writing; for hord also its built-in verification)"
  echo "- tetrahedra, min dihedral, h(M,I), h(I,M) (worst over materials, certified upper bounds in native voxels: the image's own voxels, distances in units of the smallest spacing) and topology: \`hord check IMAGE MESH --json\` against the original image"
  echo
  cat "$TABLE"
  echo
  echo "Commands (\$WORK is the scratch directory):"
  echo
  echo '```sh'
  cat "$COMMANDS"
  echo '```'
} >"$tmp_results" || die "cannot write $tmp_results"
mv "$tmp_results" "$RESULTS" || die "cannot write $RESULTS"
echo "run_benchmark: wrote $RESULTS" >&2
