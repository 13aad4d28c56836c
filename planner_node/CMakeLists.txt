add_executable(planner_node planner_node.cpp)
target_link_libraries(planner_node PRIVATE formation_nodes formation_runtime formation_transport formation_io formation_core)
if(FORMATION_BUILD_PYTHON)
  # Checks a Python law's params as the robots do (navigation.law, tracking.controller: python:...).
  target_link_libraries(planner_node PRIVATE formation_python_laws)
endif()
