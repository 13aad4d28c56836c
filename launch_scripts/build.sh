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
# another job links or waits on the disk), GENERATOR (default Ninja when
# ninja is installed, as install_deps.sh does: it starts a target's files
# before the libraries it links are done, which make does not, and spends
# less time in itself, docs/testing.md; a build directory keeps the
# generator it was configured with).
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
generator=()
if [ ! -f "$build_dir/CMakeCache.txt" ] && [[ " ${cmake_args[*]} " != *" -G"* ]]; then
  if [ -n "${GENERATOR:-}" ]; then
    generator=(-G "$GENERATOR")
  elif command -v ninja >/dev/null; then
    generator=(-G Ninja)
  fi
fi
cmake -S "$root" -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" "${cmake_args[@]}" >/dev/null
cmake --build "$build_dir" -j"${JOBS:-$(($(nproc) + 1))}" "${targets[@]}"
