# formation_launch: the launcher of multi-process runs (run_scenario.sh runs
# it), the participant/port plan and the DDS-domain lock. No DDS: it starts
# the node programs and reads the scenario with formation_io.
add_library(formation_launch_lib STATIC
  src/crash_report.cpp
  src/domain_lock.cpp
  src/participant_plan.cpp
  src/process.cpp
  src/run_scenario.cpp
  src/supervisor.cpp)
target_include_directories(formation_launch_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(formation_launch_lib PUBLIC formation_io formation_core)

add_executable(formation_launch main.cpp)
target_link_libraries(formation_launch PRIVATE formation_launch_lib formation_io CLI11::CLI11
                                               nlohmann_json::nlohmann_json)
target_compile_definitions(formation_launch PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                    FORMATION_BUILD_DIR="${CMAKE_BINARY_DIR}")
if(FORMATION_BUILD_PYTHON)
  target_link_libraries(formation_launch PRIVATE formation_python_laws)
endif()
