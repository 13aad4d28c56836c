# Tests of the live view (formation_spy serve, tools/viewer; docs/viewer.md):
# LABELS view. They start real runs through launch_scripts/run_scenario.sh on
# private DDS domains and share the RESOURCE_LOCK of the multi-process tests.
#   view.scene:    the derived state (left / lost, r*, outlines), GoogleTest
#   view.protocol: an independent Foxglove WebSocket client (python3-websockets)
#   view.browser:  headless Chromium via puppeteer-core (npm, tests/view/install_js.sh)
if(NOT TARGET formation_spy)
  return()
endif()

add_executable(formation_view_tests scene_view_test.cpp)
target_link_libraries(formation_view_tests PRIVATE formation_spy_lib GTest::gtest_main)
add_test(NAME view.scene COMMAND formation_view_tests)
set_tests_properties(view.scene PROPERTIES LABELS view TIMEOUT 30)

function(formation_view_test name timeout script)
  add_test(NAME view.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(view.${name} PROPERTIES
    TIMEOUT ${timeout}
    LABELS view
    RESOURCE_LOCK formation_view
    ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
endfunction()
# RESOURCE_LOCK formation_view: one view test at a time, beside the chain of
# timed tests (formation_integration) rather than in it: a paced run and a
# browser that wait on each other tolerate one other job on the machine, as
# the timed tests tolerate the fuzz build (docs/testing.md).

formation_view_test(protocol 200 test_view_protocol.sh)  # 36-93 s measured here
# Chromium takes up to ~10 s to start on a loaded 2-core machine, twice:
# 70-150 s measured here under the load of six other engineers, before the
# third (late-join) run was added.
formation_view_test(browser 420 test_view_browser.sh)
# COST 3, below the 5 or more of every test of the timed chain: while the
# fuzz build holds one of the two slots, the other runs the chain, not the
# view tests; they follow the fuzz build in its slot, before the tests
# without COST (numbered before them: on a clean clone they were the last
# two tests of the run, the view.browser its tail).
set_tests_properties(view.protocol view.browser PROPERTIES COST 3)
# Foxglove's own client library (@foxglove/ws-protocol) on every channel of
# a --view run: per-channel timestamp order and schema validation against
# the advertised and Foxglove's published schemas. About 25 s.
formation_view_test(foxglove_client 120 test_view_foxglove_client.sh)
set_tests_properties(view.foxglove_client PROPERTIES COST 3)
