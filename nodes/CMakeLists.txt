# formation_nodes: the node logic of a multi-process run, unit-tested
# without a participant (tests/nodes/): the world's lockstep collector, a
# robot's exchange state and on-board software, the admission of received
# samples and the table of who may write what (topic_rules.hpp). Its one DDS
# part is endpoints.hpp (a node's inbound topic as one object: filter,
# topic, reader, condition, admission), so it links Cyclone through
# formation_transport; it records through formation_io (lockstep_collector).
# The node programs wire it to DDS; formation_spy rebuild feeds the
# collector from a recording.
add_library(formation_nodes STATIC
  src/admission.cpp
  src/lockstep_collector.cpp
  src/robot_exchange.cpp)
target_include_directories(formation_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(formation_nodes PUBLIC formation_transport formation_io formation_core formation_msgs)
target_compile_features(formation_nodes PUBLIC cxx_std_20)
