# Sourced by every test script that needs something from the machine (root
# for network namespaces, openssl, clang, ddsperf, ...). missing_prerequisite
# WHAT ends the test:
#   - with exit 77, which ctest reports as "skipped" (never as passed), when
#     FORMATION_REQUIRE_ALL is unset or 0 (a developer's machine);
#   - with exit 1 (a failure naming WHAT) when FORMATION_REQUIRE_ALL=1, as
#     .ci/run sets it: CI must run every test (docs/testing.md). The only
#     tests that may still skip there are listed in tests/allowed_skips.txt;
#     launch_scripts/run_tests.sh checks the skips of a run against it.
missing_prerequisite() {
  if [ "${FORMATION_REQUIRE_ALL:-0}" = 1 ]; then
    echo "FAIL: missing prerequisite: $* (FORMATION_REQUIRE_ALL=1: every test must run; install it with launch_scripts/install_deps.sh or run as root)" >&2
    exit 1
  fi
  echo "SKIP: missing prerequisite: $*"
  exit 77
}
