# transport/ in two parts:
#   dds/      formation_dds: generic RAII C++20 wrappers over the Cyclone DDS
#             C API (participant, topic, reader, writer, QoS object, waitset,
#             listener, errors, durations, the loopback configuration).
#             Knows nothing of this project's messages.
#             Include prefix formation_dds/, namespace formation::dds.
#   protocol/ formation_transport: this project's protocol on top of it (QoS
#             profiles, topics, message conversions and checks, start-up
#             barrier, hostile-input rules). Include prefix
#             formation_transport/, namespace formation::transport.
# The node runtime (exit codes, listener loop, options, logging, signals,
# timing) is runtime/, above this. docs/dds.md#layers; docs/dds.md also says
# what the code relies on from Cyclone.
add_library(formation_dds STATIC
  dds/src/config.cpp
  dds/src/endpoint.cpp
  dds/src/entity.cpp
  dds/src/error.cpp
  dds/src/listener.cpp
  dds/src/participant.cpp
  dds/src/qos_object.cpp
  dds/src/reader.cpp
  dds/src/topic.cpp
  dds/src/waitset.cpp)
target_include_directories(formation_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/dds/include)
target_link_libraries(formation_dds PUBLIC CycloneDDS::ddsc)
target_compile_features(formation_dds PUBLIC cxx_std_20)

add_library(formation_transport STATIC
  protocol/src/barrier.cpp
  protocol/src/convert.cpp
  protocol/src/hostile.cpp
  protocol/src/qos.cpp
  protocol/src/rejection_log.cpp)
target_include_directories(formation_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/protocol/include)
target_link_libraries(formation_transport PUBLIC formation_dds formation_msgs formation_core spdlog::spdlog)
target_compile_features(formation_transport PUBLIC cxx_std_20)

# The same loopback configuration as a file, for scripts and tools.
set(FORMATION_LOOPBACK_XML ${CMAKE_CURRENT_SOURCE_DIR}/config/loopback.xml
  CACHE INTERNAL "Cyclone DDS loopback-only configuration file")
