#!/usr/bin/env bash
# The fast unit tests built with AddressSanitizer and UBSan (build-asan/).
#   scripts/test-sanitizers.sh [CTEST ARGS...]
# Not part of CI (it would exceed the suite's time budget); run it before
# changing decimation, I/O or the 2D pipeline. Leaks inside ITK's niftiio are
# suppressed (tests/sanitizers/lsan.supp).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --tests >/dev/null
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Release -DHORD_SANITIZE=ON >/dev/null
cmake --build build-asan -j"$(nproc)"
export LSAN_OPTIONS="suppressions=$(pwd)/tests/sanitizers/lsan.supp"
export UBSAN_OPTIONS=print_stacktrace=1
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" -L unit -E "EveryTwoByTwoByTwo|RandomImages|PhantomsAllBounds|Angles" "$@"
