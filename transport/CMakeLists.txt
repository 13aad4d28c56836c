# formation_transport: thin RAII C++20 layer over the Cyclone DDS C API
# (participants, typed topics/writers/readers, waitsets, QoS profiles, the
# loopback configuration and the start-up barrier).
add_library(formation_transport STATIC
  src/barrier.cpp
  src/config.cpp
  src/convert.cpp
  src/endpoint.cpp
  src/entity.cpp
  src/error.cpp
  src/hostile.cpp
  src/listener.cpp
  src/node_runtime.cpp
  src/participant.cpp
  src/qos.cpp
  src/rejection_log.cpp
  src/reader.cpp
  src/topic.cpp
  src/waitset.cpp)
target_include_directories(formation_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(formation_transport PUBLIC formation_msgs formation_core CycloneDDS::ddsc CLI11::CLI11 spdlog::spdlog)
target_compile_features(formation_transport PUBLIC cxx_std_20)

# The same loopback configuration as a file, for scripts and tools.
set(FORMATION_LOOPBACK_XML ${CMAKE_CURRENT_SOURCE_DIR}/config/loopback.xml
  CACHE INTERNAL "Cyclone DDS loopback-only configuration file")
