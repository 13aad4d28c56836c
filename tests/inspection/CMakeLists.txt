# Tests of the inspection tool formation_spy (tools/formation_spy,
# docs/inspection.md): LABELS inspection. The scripts start real runs through
# launch_scripts/run_scenario.sh on private DDS domains (formation_launch
# lock-domain, the lock every run takes) and need formation_spy, formation_sim and the three
# nodes built in this tree.
#
# RESOURCE_LOCK formation_integration: they run one at a time with each
# other and with the multi-process integration tests (tests/integration), so
# no timing check sees a machine loaded by two runs (2-core CI). Total about
# 40-60 s; every test has its own TIMEOUT with room for a loaded machine.
if(NOT TARGET formation_spy)
  return()
endif()

add_executable(formation_spy_tests codec_test.cpp schema_test.cpp)
target_link_libraries(formation_spy_tests PRIVATE formation_spy_lib GTest::gtest_main)
add_test(NAME inspection.codec COMMAND formation_spy_tests)
set_tests_properties(inspection.codec PROPERTIES LABELS inspection TIMEOUT 30)

set(FORMATION_SPY_TEST_DIR ${CMAKE_CURRENT_SOURCE_DIR})
# formation_spy_test(NAME TIMEOUT_S SCRIPT [PROPERTIES...])
function(formation_spy_test name timeout script)
  add_test(NAME inspection.${name}
           COMMAND bash ${FORMATION_SPY_TEST_DIR}/${script}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(inspection.${name} PROPERTIES
    TIMEOUT ${timeout}
    LABELS inspection
    RESOURCE_LOCK formation_integration
    COST 5  # a test of the timed chain: before the tests without COST (docs/testing.md)
    ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}"
    ${ARGN})
endfunction()

# Exit 77 (tests/prerequisites.sh): a skip, a failure in CI.
formation_spy_test(cli 60 test_spy_cli.sh SKIP_RETURN_CODE 77)
formation_spy_test(lockstep 120 test_spy_lockstep.sh COST 23)  # COST: start long tests first
formation_spy_test(realtime 90 test_spy_realtime.sh)
# Network namespaces (root / CAP_NET_ADMIN): skipped with exit 77 elsewhere
# (a failure with FORMATION_REQUIRE_ALL=1, tests/prerequisites.sh).
formation_spy_test(netns_multihost 120 test_netns_multihost.sh SKIP_RETURN_CODE 77)
