# formation_nodes: the node logic of a multi-process run, without DDS (no
# participant, reader or writer): the world's lockstep collector, a robot's
# exchange state and on-board software, and the admission of received
# samples. The node programs wire it to DDS; formation_spy rebuild feeds the
# collector from a recording. Unit-tested in tests/nodes/.
add_library(formation_nodes STATIC
  src/admission.cpp
  src/lockstep_collector.cpp
  src/robot_exchange.cpp)
target_include_directories(formation_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(formation_nodes PUBLIC formation_transport formation_io formation_core formation_msgs)
target_compile_features(formation_nodes PUBLIC cxx_std_20)
