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
  schema.cpp
  project_topics.cpp
  discovery.cpp
  recording.cpp
  mcap_writer.cpp
  mcap_reader.cpp
  mcap_recording.cpp
  mcap_scene.cpp
  cmd_list.cpp
  cmd_echo.cpp
  cmd_wait_for.cpp
  cmd_record.cpp
  cmd_rebuild.cpp
  cmd_replay.cpp
  cmd_convert.cpp
  cmd_serve.cpp
  bridge_channels.cpp
  run_control_service.cpp
  recording_player.cpp
  foxglove_server.cpp
  scene_view.cpp
  run_history.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/viewer_files.cpp)
target_include_directories(formation_spy_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(ZLIB REQUIRED)  # crc32 of the MCAP records
target_link_libraries(formation_spy_lib PUBLIC formation_nodes
  formation_runtime formation_transport formation_io formation_core CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(formation_spy_lib PRIVATE ZLIB::ZLIB)

# serve (docs/viewer.md): Boost.Beast (header-only) for HTTP and WebSocket,
# and the page of tools/viewer/ compiled in by ws_embed.cmake.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
target_link_libraries(formation_spy_lib PRIVATE Boost::headers Threads::Threads)
set(FORMATION_VIEWER_DIR ${PROJECT_SOURCE_DIR}/tools/viewer)
set(FORMATION_VIEWER_FILES index.html viewer.js viewer.css plots.js run_controls.js)
list(TRANSFORM FORMATION_VIEWER_FILES PREPEND ${FORMATION_VIEWER_DIR}/ OUTPUT_VARIABLE viewer_paths)
string(REPLACE ";" "," viewer_list "${FORMATION_VIEWER_FILES}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/viewer_files.cpp
  COMMAND ${CMAKE_COMMAND} -DDIR=${FORMATION_VIEWER_DIR} -DFILES=${viewer_list}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/viewer_files.cpp -P ${CMAKE_CURRENT_SOURCE_DIR}/ws_embed.cmake
  DEPENDS ${viewer_paths} ${CMAKE_CURRENT_SOURCE_DIR}/ws_embed.cmake
  COMMENT "Embedding the live page (tools/viewer) into formation_spy"
  VERBATIM)
target_compile_definitions(formation_spy_lib PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(formation_spy main.cpp)
target_link_libraries(formation_spy PRIVATE formation_spy_lib)
