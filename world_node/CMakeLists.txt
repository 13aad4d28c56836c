add_executable(world_node main.cpp world.cpp run_control.cpp)
target_link_libraries(world_node PRIVATE formation_nodes formation_runtime formation_transport formation_io formation_core)
target_compile_definitions(world_node PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(FORMATION_BUILD_PYTHON)
  # Checks a Python law's params as the robots do (navigation.law, tracking.controller: python:...).
  target_link_libraries(world_node PRIVATE formation_python_laws)
endif()
