# Unit tests of the node logic (nodes/): no DDS participant, one process.
add_executable(formation_nodes_tests
  admission_test.cpp
  lockstep_collector_test.cpp
  relay_test.cpp
  robot_exchange_test.cpp)
target_link_libraries(formation_nodes_tests PRIVATE formation_nodes GTest::gtest_main)
target_compile_definitions(formation_nodes_tests PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(formation_nodes_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS nodes)
