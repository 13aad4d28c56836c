# formation_spy: inspection, recording and replay of a run's DDS traffic
# (docs/inspection.md). Built on the Cyclone DDS C API via formation_transport.
# Everything but main() is in formation_spy_lib, which the tests
# (tests/inspection) link too.
if(NOT FORMATION_BUILD_DDS)
  return()
endif()
add_library(formation_spy_lib STATIC
  common.cpp
  session.cpp
  codec.cpp
  project_topics.cpp
  discovery.cpp
  recording.cpp
  cmd_list.cpp
  cmd_echo.cpp
  cmd_wait_for.cpp
  cmd_record.cpp
  cmd_rebuild.cpp
  cmd_replay.cpp)
target_include_directories(formation_spy_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(formation_spy_lib PUBLIC formation_nodes
  formation_transport formation_io formation_core CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(formation_spy_lib PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(formation_spy main.cpp)
target_link_libraries(formation_spy PRIVATE formation_spy_lib)
