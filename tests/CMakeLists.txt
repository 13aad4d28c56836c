# Test code is compiled at -O1 (the code under test is not: the libraries
# and programs the tests run keep the build type's flags). The tests' own
# code needs no speed, and -O1 compiles it 20-35 % faster; -ffp-contract=off
# holds at every level, so what a test computes itself has the same bits.
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O1)
endif()

# Unit tests of the core and the I/O layer (GoogleTest), one binary.
file(GLOB FORMATION_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(formation_unit_tests ${FORMATION_UNIT_TESTS})
# Compiled in batches of files (unity build): the gtest and Eigen headers are
# parsed once per batch, not once per file. Helpers of a test file live in its
# anonymous namespace, which a batch shares: shared ones go to test_support.hpp.
set_target_properties(formation_unit_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE BATCH
                      UNITY_BUILD_BATCH_SIZE 5)
target_link_libraries(formation_unit_tests PRIVATE formation_io formation_core formation_worker_pool GTest::gtest_main)
target_compile_definitions(formation_unit_tests PRIVATE
  FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(formation_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
# The 64-robot team of scenarios/team64_alpha3.yaml against the same team
# with a ten times smaller sample time (docs/model.md#the-held-exchange):
# same end state, same final positions, over the whole 8 s (cut to 5 s, the
# fine run is still creeping at 0.028 m/s, near the classifier's 0.03 m/s of
# "at rest"). The fine run is 80 000 samples of 64 robots (about a minute),
# hence the COST.
add_test(NAME unit.team64_finer_exchange
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/unit/team64_finer_exchange.py
          ${CMAKE_BINARY_DIR}/sim/formation_sim ${PROJECT_SOURCE_DIR})
set_tests_properties(unit.team64_finer_exchange PROPERTIES TIMEOUT 900 LABELS unit COST 60)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/transport/CMakeLists.txt AND FORMATION_BUILD_DDS)
  add_subdirectory(transport)
endif()
if(FORMATION_BUILD_DDS)
  add_subdirectory(nodes)  # the node logic (nodes/), without DDS entities
endif()
foreach(dir integration inspection reliability scale)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt AND FORMATION_BUILD_DDS)
    add_subdirectory(${dir})
  endif()
endforeach()

# Golden trajectory hashes of the shipped scenarios (formation_sim only).
add_subdirectory(golden)
if(FORMATION_BUILD_DDS)
  add_subdirectory(mcap)  # MCAP recordings (label mcap)
endif()

# Command-line behaviour of the programs (help, bad input, run directory).
if(FORMATION_BUILD_DDS)
  add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh)
  set_tests_properties(cli PROPERTIES TIMEOUT 60 LABELS cli
    ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR};SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  # launch_scripts/make_security.sh never prompts (an encrypted CA key).
  add_test(NAME cli_no_prompt COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_no_prompt.sh)
  set_tests_properties(cli_no_prompt PROPERTIES TIMEOUT 120 LABELS cli SKIP_RETURN_CODE 77
    ENVIRONMENT "SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
# docs/scenarios.md's walk-through: examples/scenarios/first_scenario.yaml
# (extends:, --print-scenario, --force).
add_test(NAME first_scenario COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_first_scenario.sh)
set_tests_properties(first_scenario PROPERTIES TIMEOUT 120 LABELS cli
  ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR};SOURCE_DIR=${PROJECT_SOURCE_DIR}")
# tests/ctest_summary.py, the summary that decides CI, on JUnit files and
# build trees made by the test (counts, skip reasons, --strict verdicts).
add_test(NAME ctest_summary
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_ctest_summary.py
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(ctest_summary PROPERTIES TIMEOUT 60 LABELS cli)
add_subdirectory(view)  # live view: formation_spy serve and the page (LABELS view)
