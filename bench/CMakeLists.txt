# Benchmarks and the tests that the speed-ups change no bit (docs/benchmarks.md).
#   formation_bench_tests  the team step is the single-agent step bit for bit,
#                          far-field error (the formatter's bit-exactness
#                          test is a unit test: tests/unit/test_number_format.cpp)
#   formation_alloc_tests  no operator new per step (core and recorder)
#   formation_sim_bench    throughput of the simulator core for N robots
#   formation_dds_floor    the DDS part of a lockstep step alone (needs DDS),
#                          --exchange direct | star | relay
#   bench.dds_floor_exchanges  ctest: each exchange runs 50 steps (smoke test)
# bench/run_all.sh runs everything and writes docs/benchmarks.md.
if(FORMATION_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()

add_executable(formation_sim_bench sim_bench.cpp)
target_link_libraries(formation_sim_bench PRIVATE formation_io formation_core CLI11::CLI11)

if(FORMATION_BUILD_DDS)
  # floor.idl: the bench-only tick of --exchange relay (not a project type).
  idlc_generate(TARGET formation_bench_msgs
    FILES ${CMAKE_CURRENT_SOURCE_DIR}/floor.idl
    WARNINGS no-implicit-extensibility)
  add_executable(formation_dds_floor dds_floor.cpp)
  target_link_libraries(formation_dds_floor PRIVATE formation_transport formation_io formation_bench_msgs)
endif()

if(NOT FORMATION_BUILD_TESTS)
  return()
endif()

add_executable(formation_bench_tests core_equivalence_test.cpp)
# It also tests the core's internal lane functions (core/src/repulsion.hpp).
target_link_libraries(formation_bench_tests PRIVATE formation_io formation_core_internals
                      GTest::gtest_main)

add_executable(formation_alloc_tests alloc_test.cpp)
target_link_libraries(formation_alloc_tests PRIVATE formation_io formation_core GTest::gtest_main)
target_compile_definitions(formation_alloc_tests PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# This directory is added before the top level enables testing.
enable_testing()
include(GoogleTest)
gtest_discover_tests(formation_bench_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60 LABELS bench)
gtest_discover_tests(formation_alloc_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60 LABELS bench)

if(TARGET formation_dds_floor)
  add_test(NAME bench.dds_floor_exchanges
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/floor_smoke.sh $<TARGET_FILE:formation_dds_floor>)
  set_tests_properties(bench.dds_floor_exchanges PROPERTIES TIMEOUT 120 LABELS bench)
endif()
