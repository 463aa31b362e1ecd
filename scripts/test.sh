#!/usr/bin/env bash
# Quick start 2: set up (with the test dependencies and real data), build and
# run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --tests
export HORD_REQUIRE_REAL_DATA=1
ctest --test-dir build --output-on-failure -j"$(nproc)" "$@"
