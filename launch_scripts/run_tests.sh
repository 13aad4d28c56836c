#!/usr/bin/env bash
# Installs, builds and runs every test (unit, transport and multi-process
# integration tests, the benchmarks' tests, the fuzz corpus tests) with
# ctest, then prints how many tests ran, passed, failed and skipped, and why
# each skipped one did (tests/ctest_summary.py).
# Exits non-zero when any test fails.
#
# FORMATION_REQUIRE_ALL=1 (.ci/run sets it; docs/testing.md): every test must
# run. A test whose prerequisite is missing (root for network namespaces,
# openssl, clang, ddsperf...) fails naming it instead of skipping; a skip not
# listed in tests/allowed_skips.txt fails the run; configure fails when a test
# group of tests/expected_groups.txt is not built.
#
# Usage: launch_scripts/run_tests.sh [extra ctest arguments]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
strict=OFF
[ "${FORMATION_REQUIRE_ALL:-0}" = 1 ] && strict=ON
phase_start=$SECONDS
"$root/launch_scripts/build.sh" -DFORMATION_BUILD_TESTS=ON -DFORMATION_BUILD_BENCH=ON \
  -DFORMATION_BUILD_FUZZ=ON -DFORMATION_REQUIRE_ALL=$strict
echo "run_tests: installed and built in $((SECONDS - phase_start)) s"
build_dir=${BUILD_DIR:-$root/build}
cd "$build_dir"
junit=$build_dir/Testing/junit.xml
rm -f "$junit"
rc=0
ctest_start=$SECONDS
FORMATION_REQUIRE_ALL=${FORMATION_REQUIRE_ALL:-0} \
  ctest --output-on-failure --timeout 600 -j"$(nproc)" --output-junit "$junit" "$@" || rc=$?
echo "run_tests: ctest ran for $((SECONDS - ctest_start)) s"
summary_args=()
[ "$strict" = ON ] && summary_args+=(--strict)
src=$root/tests
python3 "$src/ctest_summary.py" "$junit" --allowed "$src/allowed_skips.txt" \
  --groups "$src/expected_groups.txt" --build-dir "$build_dir" "${summary_args[@]}" || {
  s=$?
  [ $rc -ne 0 ] || rc=$s
}
exit $rc
