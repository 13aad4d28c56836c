# Hostile-input tests (docs/multiprocess.md, "Hostile input"): a rogue participant on a run's domain.
#   hostile.rogue: rogue_publisher publishes every kind of bad sample during
#     a lockstep run; the trajectory is formation_sim's byte for byte and the
#     nodes' counters show each kind rejected.
#   hostile.flood: rogue_publisher floods every topic for ~20 s during a run;
#     the nodes' resident memory stays bounded.
# flood checks memory over a real-time run: one at a time with the other
# timed multi-process tests (RESOURCE_LOCK formation_integration). rogue is a
# paced lockstep run that checks bytes and counters, no timing (its
# rate-limit bound follows the run's measured wall time): it takes the lock
# of the byte-identity runs (formation_lockstep, docs/testing.md). All need
# the nodes and formation_sim built here.

# rogue.idl: the real types with larger bounds, for oversized samples.
idlc_generate(TARGET rogue_msgs_idl
  FILES ${CMAKE_CURRENT_SOURCE_DIR}/rogue.idl
  NO_TYPE_INFO
  WARNINGS no-implicit-extensibility)
get_target_property(ROGUE_MSGS_SOURCES rogue_msgs_idl INTERFACE_SOURCES)
add_library(rogue_msgs STATIC ${ROGUE_MSGS_SOURCES})
add_dependencies(rogue_msgs rogue_msgs_idl_generate)
target_include_directories(rogue_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(rogue_msgs PUBLIC CycloneDDS::ddsc)

add_executable(rogue_publisher rogue_publisher.cpp)
target_link_libraries(rogue_publisher PRIVATE formation_transport rogue_msgs)

# hostile.rogue_relay: hostile.rogue in exchange relay (robots read no
#   robot_output; the world relays only its robots' own outputs).
foreach(mode rogue flood rogue_relay)
  set(args ${mode})
  if(mode STREQUAL "rogue_relay")
    set(args rogue relay)
  endif()
  add_test(NAME hostile.${mode}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_hostile.sh ${args}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set(lock formation_lockstep)
  set(cost 2)  # beside the chain, as the byte-identity runs (docs/testing.md)
  if(mode STREQUAL "flood")
    # Not beside the sanitized build either (faults.sanitized.build).
    set(lock formation_integration formation_flood_quiet)
    set(cost 28)  # typical seconds: start long tests first
  endif()
  set_tests_properties(hostile.${mode} PROPERTIES
    LABELS hostile
    TIMEOUT 90
    RESOURCE_LOCK "${lock}"
    COST ${cost}
    ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR};ROGUE=$<TARGET_FILE:rogue_publisher>")
endforeach()
