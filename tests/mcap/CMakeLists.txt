# MCAP recordings of formation_spy (tools/formation_spy/mcap_*.hpp,
# docs/inspection.md "MCAP recordings"): LABELS mcap.
#   mcap.unit       writer/reader round trip, every truncation and changed
#                   byte rejected, recordings <-> MCAP (GoogleTest, < 1 s);
#   mcap.recording  a live lockstep run recorded as MCAP and as JSON lines,
#                   conversions both ways, every file also read by an
#                   independent reader (@mcap/core from npm, installed by
#                   install_js.sh into this folder), rebuild from MCAP
#                   byte-identical to the run, corrupt files rejected. Needs
#                   node + npm (launch_scripts/install_deps.sh) and, on first
#                   use, the npm registry.
if(NOT TARGET formation_spy)
  return()
endif()

add_executable(formation_mcap_tests mcap_test.cpp)
target_link_libraries(formation_mcap_tests PRIVATE formation_spy_lib GTest::gtest_main)
add_test(NAME mcap.unit COMMAND formation_mcap_tests)
set_tests_properties(mcap.unit PROPERTIES LABELS mcap TIMEOUT 60)

add_test(NAME mcap.recording
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mcap_recording.sh
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(mcap.recording PROPERTIES
  TIMEOUT 180
  LABELS mcap
  RESOURCE_LOCK formation_integration
  COST 12  # typical seconds: ctest starts long tests first
  ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
