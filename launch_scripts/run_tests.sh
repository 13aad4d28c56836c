#!/usr/bin/env bash
# Installs, builds and runs every test (unit, transport and multi-process
# integration tests, the benchmarks' tests, the fuzz corpus tests) with
# ctest. Exits non-zero when any test fails.
# Usage: launch_scripts/run_tests.sh [extra ctest arguments]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/launch_scripts/build.sh" -DFORMATION_BUILD_TESTS=ON -DFORMATION_BUILD_BENCH=ON \
  -DFORMATION_BUILD_FUZZ=ON
build_dir=${BUILD_DIR:-$root/build}
cd "$build_dir"
ctest --output-on-failure --timeout 600 -j"$(nproc)" "$@"
