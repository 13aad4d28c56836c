#!/usr/bin/env bash
# Installs what is missing (launch_scripts/install_deps.sh), then configures
# and builds the project into build/ (Release unless BUILD_TYPE says otherwise).
#
# Usage: launch_scripts/build.sh [--target T]... [extra cmake -D options]
#   --target T  build only target T (repeatable; default: everything the
#               configuration enables)
# By default the configuration leaves the tests, the benchmarks and the fuzz
# targets out (FORMATION_BUILD_TESTS, _BENCH, _FUZZ are OFF); run_tests.sh
# turns them on. With -DFORMATION_BUILD_TESTS=ON the test packages (GoogleTest,
# clang, ...) are installed too.
# Environment: BUILD_DIR (default build/), BUILD_TYPE (default Release),
# JOBS (default nproc + 1: one job more than cores keeps them busy while
# another job links or waits on the disk).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
targets=() cmake_args=() profile=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
    --target) targets+=(--target "${2:?--target needs a target name}"); shift 2 ;;
    -DFORMATION_BUILD_TESTS=ON|-DFORMATION_BUILD_FUZZ=ON) profile=(--tests); cmake_args+=("$1"); shift ;;
    *) cmake_args+=("$1"); shift ;;
  esac
done
"$root/launch_scripts/install_deps.sh" "${profile[@]}"
build_dir=${BUILD_DIR:-$root/build}
cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" "${cmake_args[@]}" >/dev/null
cmake --build "$build_dir" -j"${JOBS:-$(($(nproc) + 1))}" "${targets[@]}"
