# Large teams over DDS (LABELS scale; docs/dds.md, "Start-up of large
# teams"). test_netns_scale.sh: run_scenario.sh --netns spreads a relay run
# of 192 robot processes over 3 network namespaces (past the participant
# indices of one domain on one address) and checks the bytes against
# formation_sim. Needs root for the namespaces: skipped with exit 77
# elsewhere, a failure with FORMATION_REQUIRE_ALL=1 (tests/prerequisites.sh).
# netns_relay_192 takes RESOURCE_LOCK formation_integration and
# formation_lockstep: no other multi-process run beside it (its start-up of
# 194 processes fills both cores). netns_direct (8 processes, bytes only)
# takes formation_lockstep, as the other byte-identity runs.
if(NOT TARGET formation_sim_bench)
  return()
endif()
function(formation_scale_test name timeout)
  add_test(NAME scale.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_netns_scale.sh ${ARGN}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(scale.${name} PROPERTIES
    TIMEOUT ${timeout}
    LABELS scale
    SKIP_RETURN_CODE 77
    RESOURCE_LOCK formation_lockstep
    COST 2  # beside the chain, as the byte-identity runs (docs/testing.md)
    ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
endfunction()
# The mechanics with the direct exchange: 6 robots, 2 per namespace.
formation_scale_test(netns_direct 90 6 direct 3)
# 192 robot processes (relay, discovery hub) over 3 namespaces, 64 each: past
# the 120 participant indices of one domain on one address. 73 s at load 22;
# a start-up of more than 60 s was seen on the loaded shared machine (the
# test allows 150 s: the start-up of 194 processes is most of its time).
formation_scale_test(netns_relay_192 300 192 relay 3)
set_tests_properties(scale.netns_relay_192 PROPERTIES COST 80  # typical seconds: started first
  RESOURCE_LOCK "formation_integration;formation_lockstep")
