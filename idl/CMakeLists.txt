# formation_msgs: the DDS message types, generated from formation.idl by idlc
# (C sources; C++ code includes "formation.h", which is extern "C"-guarded).
#
# idlc_generate() makes an INTERFACE library whose generated .c is compiled
# into every target that links it, directly or transitively (so once per
# library and again per executable). It is therefore generated under the name
# formation_msgs_idl and the sources are compiled once into the STATIC library
# formation_msgs, which is what the rest of the tree links.
# Type information is kept (no NO_TYPE_INFO): inspection tools need it.
idlc_generate(TARGET formation_msgs_idl
  FILES ${CMAKE_CURRENT_SOURCE_DIR}/formation.idl
  WARNINGS no-implicit-extensibility)

get_target_property(FORMATION_MSGS_SOURCES formation_msgs_idl INTERFACE_SOURCES)
add_library(formation_msgs STATIC ${FORMATION_MSGS_SOURCES})
add_dependencies(formation_msgs formation_msgs_idl_generate)
target_include_directories(formation_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(formation_msgs PUBLIC CycloneDDS::ddsc)
set_target_properties(formation_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)
