# The launcher (launcher/): its supervision, plan and lock, without DDS.
add_executable(formation_launch_tests supervisor_test.cpp plan_lock_test.cpp)
target_link_libraries(formation_launch_tests PRIVATE formation_launch_lib GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(formation_launch_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS launcher TIMEOUT 60)
add_test(NAME launcher.lock_domain
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lock_domain.sh $<TARGET_FILE:formation_launch>)
set_tests_properties(launcher.lock_domain PROPERTIES TIMEOUT 60 LABELS launcher)
