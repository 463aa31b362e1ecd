#!/usr/bin/env bash
# Fuzzing (docs/fuzzing.md): builds the libFuzzer harnesses of tests/fuzz/
# with clang (-fsanitize=fuzzer,address,undefined) in build-fuzz/, then runs
# each for SECONDS (default 60), one at a time on one core, and prints the
# executions, coverage and crashes of each.
#   scripts/fuzz.sh [SECONDS] [HARNESS...]   fuzz (all harnesses by default)
#   scripts/fuzz.sh --seed                   regenerate the seeds (make_fuzz_seeds)
#                                            and minimise them into tests/fuzz/corpus/
#   scripts/fuzz.sh --merge [HARNESS...]     minimise the working corpora into
#                                            tests/fuzz/corpus/ (libFuzzer -merge=1)
# New inputs go to build-fuzz/corpus/<harness>/ (the stored corpus stays as it
# is until --merge); crashes, leaks, timeouts and out-of-memory inputs to
# build-fuzz/artifacts/<harness>/. Every run is appended to
# build-fuzz/fuzz-runs.tsv (date, harness, seconds, executions, coverage,
# features, findings). A finding becomes a regression input:
# tests/fuzz/regressions/<harness>/ (replayed by CTest, fuzz_replay_<harness>).
set -euo pipefail
cd "$(dirname "$0")/.."

all=(inr image vtu msh medit check mesher3d mesher2d)
mode=fuzz
seconds=60
if [[ "${1:-}" == "--seed" ]]; then mode=seed; shift
elif [[ "${1:-}" == "--merge" ]]; then mode=merge; shift
elif [[ "${1:-}" =~ ^[0-9]+$ ]]; then seconds=$1; shift
fi
harnesses=("$@")
((${#harnesses[@]})) || harnesses=("${all[@]}")

# clang and its sanitizer/libFuzzer runtimes (Debian: clang, libclang-rt-14-dev).
if ! command -v clang++ >/dev/null || ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends clang libclang-rt-14-dev >/dev/null
fi
# The other build dependencies are those of scripts/setup.sh (run it once first).
if [[ -z "${HORD_FUZZ_NO_BUILD:-}" ]]; then  # set it to run what is built as it is
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=Release -DHORD_FUZZ=ON \
  -DHORD_BUILD_TESTS=OFF -DHORD_BUILD_BENCH=OFF >/dev/null
targets=()
for h in "${harnesses[@]}"; do targets+=("fuzz_$h"); done
[[ $mode == seed ]] && targets+=(make_fuzz_seeds)
cmake --build build-fuzz -j2 --target "${targets[@]}"
fi

# Per harness: input size limit, time per input before it counts as a hang.
max_len() { case $1 in mesher3d) echo 1800 ;; mesher2d) echo 600 ;; check) echo 32768 ;; *) echo 16384 ;; esac; }
timeout_of() { case $1 in mesher*) echo 120 ;; check) echo 60 ;; *) echo 20 ;; esac; }
opts() {
  local h=$1
  local o=(-max_len="$(max_len "$h")" -timeout="$(timeout_of "$h")" -rss_limit_mb=2048 -malloc_limit_mb=1024
           -close_fd_mask="$([[ $h == image ]] && echo 3 || echo 1)" -print_final_stats=1)
  [[ -f tests/fuzz/dict/$h.dict ]] && o+=(-dict="tests/fuzz/dict/$h.dict")
  # ITK leaks on many error paths (tests/sanitizers/lsan.supp lists those
  # found); new fuzzing of the image readers looks for crashes, and leaks are
  # checked when the corpus is replayed (fuzz_replay_image, with the suppressions).
  [[ $h == image ]] && o+=(-detect_leaks=0)
  echo "${o[@]}"
}
export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=0"
export LSAN_OPTIONS="suppressions=$(pwd)/tests/sanitizers/lsan.supp"
export UBSAN_OPTIONS="print_stacktrace=1"

merge_into_repo() {  # minimised union of the stored corpus and the working one
  local h=$1 tmp
  tmp=$(mktemp -d)
  mkdir -p "tests/fuzz/corpus/$h" "build-fuzz/corpus/$h"
  # shellcheck disable=SC2046
  build-fuzz/fuzz/fuzz_"$h" -merge=1 $(opts "$h") "$tmp" "tests/fuzz/corpus/$h" "build-fuzz/corpus/$h" \
    >"build-fuzz/logs/merge-$h.log" 2>&1
  rm -rf "tests/fuzz/corpus/$h"
  mv "$tmp" "tests/fuzz/corpus/$h"
  echo "$h: $(ls "tests/fuzz/corpus/$h" | wc -l) inputs, $(du -sk "tests/fuzz/corpus/$h" | cut -f1) kB in tests/fuzz/corpus/$h"
}

mkdir -p build-fuzz/logs
if [[ $mode == seed ]]; then
  rm -rf build-fuzz/seeds
  build-fuzz/fuzz/make_fuzz_seeds build-fuzz/seeds
  for h in "${harnesses[@]}"; do
    mkdir -p "build-fuzz/corpus/$h"
    cp build-fuzz/seeds/"$h"/* "build-fuzz/corpus/$h/" 2>/dev/null || true
    merge_into_repo "$h"
  done
  exit 0
fi
if [[ $mode == merge ]]; then
  for h in "${harnesses[@]}"; do merge_into_repo "$h"; done
  exit 0
fi

printf '%-9s %8s %12s %9s %8s %8s %s\n' harness seconds executions exec/s cov ft findings
for h in "${harnesses[@]}"; do
  mkdir -p "build-fuzz/corpus/$h" "build-fuzz/artifacts/$h"
  findings() { ls "build-fuzz/artifacts/$1" | grep -cE '^(crash|leak|timeout|oom)-' || true; }  # not slow-unit-*
  before=$(findings "$h")
  log="build-fuzz/logs/$h-$(date +%Y%m%d-%H%M%S).log"
  # shellcheck disable=SC2046
  build-fuzz/fuzz/fuzz_"$h" $(opts "$h") -max_total_time="$seconds" -artifact_prefix="build-fuzz/artifacts/$h/" \
    "build-fuzz/corpus/$h" "tests/fuzz/corpus/$h" >"$log" 2>&1 || true
  execs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | tail -1 | awk '{print $2}')
  rate=$(grep -oE 'stat::average_exec_per_sec: *[0-9]+' "$log" | tail -1 | awk '{print $2}')
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$log" | tail -1)
  found=$(( $(findings "$h") - before ))
  printf '%-9s %8s %12s %9s %8s %8s %s\n' "$h" "$seconds" "${execs:-?}" "${rate:-?}" \
    "$(awk '{print $2}' <<<"${cov:-? ? ? ?}")" "$(awk '{print $4}' <<<"${cov:-? ? ? ?}")" "$found (log $log)"
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -Is)" "$h" "$seconds" "${execs:-0}" \
    "$(awk '{print $2}' <<<"${cov:-? ? ? ?}")" "$(awk '{print $4}' <<<"${cov:-? ? ? ?}")" "$found" >>build-fuzz/fuzz-runs.tsv
  if ((found)); then
    ls -t "build-fuzz/artifacts/$h" | grep -E '^(crash|leak|timeout|oom)-' | head -n "$found" | sed "s|^|    build-fuzz/artifacts/$h/|"
  fi
done
