add_executable(robot_node main.cpp robot.cpp)
target_link_libraries(robot_node PRIVATE formation_nodes formation_runtime formation_transport formation_io formation_core)
if(FORMATION_BUILD_PYTHON)
  target_link_libraries(robot_node PRIVATE formation_python_laws)  # navigation.law, tracking.controller: python:...
endif()
