# In-process tests of formation_transport (several participants in one
# process, on a private domain id, with the loopback configuration).
add_executable(formation_transport_tests
  main.cpp
  test_util.cpp
  barrier_test.cpp
  config_qos_test.cpp
  crossprocess_test.cpp
  error_test.cpp
  hostile_test.cpp
  listener_test.cpp
  output_events_test.cpp
  lifecycle_test.cpp
  roundtrip_test.cpp
  waitset_test.cpp)
# Compiled in batches of files (unity build): the gtest, Eigen and Cyclone
# headers are parsed once per batch, not once per file.
set_target_properties(formation_transport_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE BATCH
                      UNITY_BUILD_BATCH_SIZE 6)
target_link_libraries(formation_transport_tests PRIVATE formation_transport GTest::gtest)
target_compile_definitions(formation_transport_tests PRIVATE
  FORMATION_LOOPBACK_XML="${PROJECT_SOURCE_DIR}/transport/config/loopback.xml")
include(GoogleTest)
# One process per test: each picks its domain id from its pid (or
# FORMATION_TEST_DDS_DOMAIN). RESOURCE_LOCK keeps them from running
# concurrently with each other (and with other tests taking the same lock)
# under ctest -j, so two of them never share a domain by pid coincidence.
gtest_discover_tests(formation_transport_tests
  DISCOVERY_TIMEOUT 60
  PROPERTIES RESOURCE_LOCK formation_dds TIMEOUT 30 LABELS transport)
