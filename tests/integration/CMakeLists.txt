# Multi-process integration tests: bash scripts that start the real
# world_node, planner_node and robot_nodes through
# launch_scripts/run_scenario.sh (a private DDS domain per run, docs/launcher.md) and
# check the run directories they leave. They need formation_sim and the
# three nodes built in this build tree (ctest does not build them).
#
# RESOURCE_LOCK: the tests with liveliness and timing checks (and those of
# tests/reliability, inspection, view, mcap) run one at a time
# (formation_integration), so they never run beside each other (2-core CI).
# The lockstep runs that check bytes and no timing (equivalence.*,
# scheduled_malfunction, pace) take a lock of their own
# (formation_lockstep), one at a time beside the timed chain, as the unit
# tests and the fuzz build do. Every test has its own TIMEOUT, with room for
# a loaded machine.
set(FORMATION_IT_DIR ${CMAKE_CURRENT_SOURCE_DIR})

# formation_integration_test(NAME TIMEOUT_S SCRIPT [ARGS...])
function(formation_integration_test name timeout script)
  add_test(NAME integration.${name}
           COMMAND bash ${FORMATION_IT_DIR}/${script} ${ARGN}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set(lock formation_integration)
  if(name MATCHES "^(equivalence\\.|scheduled_malfunction$|pace$)")
    set(lock formation_lockstep)
  endif()
  set_tests_properties(integration.${name} PROPERTIES
    TIMEOUT ${timeout}
    LABELS integration
    RESOURCE_LOCK ${lock}
    ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
  if(lock STREQUAL "formation_integration")
    # Every test of the timed chain has a COST (5 unless a larger one is set
    # below): a free slot takes the chain's next test before any test
    # without one (docs/testing.md); without it the chain waited 50 s on a
    # clean clone while the tests numbered before it ran.
    set_tests_properties(integration.${name} PROPERTIES COST 5)
  else()
    # Beside the chain: COST 2, after the chain's next test and the view
    # tests, before the unit tests (which then fill both slots at the end).
    set_tests_properties(integration.${name} PROPERTIES COST 2)
  endif()
endfunction()

# 1. Lockstep multi-process runs == the single-process simulator, byte for byte,
#    in exchange direct and (equivalence.relay.*: fig3 has a scheduled
#    malfunction) in exchange relay.
foreach(s fig2_n4_alpha1 fig4_obstacle_alpha1 fig3_swarm_alpha1 fig5_reverse_tracking)
  formation_integration_test(equivalence.${s} 90 test_equivalence.sh ${PROJECT_SOURCE_DIR}/scenarios/${s}.yaml)
  formation_integration_test(equivalence.relay.${s} 90 test_equivalence.sh
                             ${PROJECT_SOURCE_DIR}/scenarios/${s}.yaml relay)
endforeach()
foreach(exchange direct relay)
  set(name equivalence.integrated_alpha3_obstacle_short)
  if(exchange STREQUAL "relay")
    set(name equivalence.relay.integrated_alpha3_obstacle_short)
  endif()
  formation_integration_test(${name} 120 test_equivalence.sh
                             ${FORMATION_IT_DIR}/scenarios/integrated_alpha3_obstacle_short.yaml ${exchange})
endforeach()
# A scheduled malfunction of the integrated system (robot 2 leaves at 10 s)
# in relay, cut to 14 s.
formation_integration_test(equivalence.relay.integrated_alpha3_malfunction_short 120
                           test_equivalence.sh ${FORMATION_IT_DIR}/scenarios/integrated_alpha3_malfunction_short.yaml relay)
# The simulated radio (docs/radio.md) in relay: each robot applies the channel
# to the relayed states, the world counts every link; the same seed gives
# formation_sim's trajectory and metrics.json (radio block included).
# The barrier-certificate safety layer (docs/safety.md) acting from the
# first batch: each robot_node filters its own agent on what it receives.
formation_integration_test(equivalence.relay.integrated_safe_short 90 test_equivalence.sh
                           ${FORMATION_IT_DIR}/scenarios/integrated_alpha3_obstacle_safe_short.yaml relay)
formation_integration_test(equivalence.relay.radio_fig4 90 test_equivalence.sh
                           ${FORMATION_IT_DIR}/scenarios/radio_fig4.yaml relay)
# Laws other than the paper's (docs/extending.md): each robot_node builds its
# own law object from the scenario, as formation_sim does for each robot.
formation_integration_test(equivalence.consensus_ring6 90 test_equivalence.sh
                           ${PROJECT_SOURCE_DIR}/scenarios/consensus_ring6.yaml)
formation_integration_test(equivalence.relay.backstepping_circle 90 test_equivalence.sh
                           ${PROJECT_SOURCE_DIR}/scenarios/backstepping_circle.yaml relay)
formation_integration_test(equivalence.relay.integrated_consensus_short 120 test_equivalence.sh
                           ${FORMATION_IT_DIR}/scenarios/integrated_consensus_short.yaml relay)
formation_integration_test(equivalence.integrated_backstepping_short 120 test_equivalence.sh
                           ${FORMATION_IT_DIR}/scenarios/integrated_backstepping_short.yaml)
# A law built outside the repository: cmake --install, examples/law_plugin
# built against the prefix, run by formation_sim and over DDS (same bytes).
formation_integration_test(equivalence.law_plugin 240 test_law_plugin.sh)
# A diverged run (the integrated obstacle run without the agents' speed
# limit) fails over DDS at formation_sim's step, with its reason and rows.
foreach(exchange direct relay)
  formation_integration_test(equivalence.diverged.${exchange} 90 test_diverged.sh ${exchange})
endforeach()
# Contacts of the robots' bodies (docs/run_directory.md#contacts): events,
# metrics and a contacts: fail run over DDS are formation_sim's.
formation_integration_test(equivalence.contacts 120 test_contacts.sh)
# 2. A scheduled malfunction (Fig. 3).
formation_integration_test(scheduled_malfunction 90 test_scheduled_malfunction.sh)
# 3. kill -9 of a robot, at three times of the run (simulated seconds).
foreach(t 2 8 15)
  formation_integration_test(kill_robot.at_${t}s 120 test_kill_robot.sh ${t})
  set_tests_properties(integration.kill_robot.at_${t}s PROPERTIES COST 8)  # typical seconds: start long tests first
endforeach()
#    The same in exchange relay (the world relays the others' states; the
#    killed robot's last one until it is lost).
formation_integration_test(kill_robot.relay_at_8s 120 test_kill_robot.sh 8 relay)
# 4. kill -9 of the planner.
formation_integration_test(kill_planner 120 test_kill_planner.sh)
# 5. A robot never started.
formation_integration_test(startup_missing_robot 60 test_startup_missing_robot.sh)
# 6. kill -9 of the world.
formation_integration_test(kill_world 120 test_kill_world.sh)
# 7. SIGINT to run_scenario.sh.
formation_integration_test(sigint 120 test_sigint.sh)
# 8. Real-time clock.
formation_integration_test(realtime 60 test_realtime.sh)
# A bad scenario.
formation_integration_test(bad_scenario 30 test_bad_scenario.sh)
# 9. The end of a run is bounded: a robot or the world frozen for good, and
#    --timeout (run_scenario.sh stops, says who, and returns).
foreach(mode robot world timeout)
  formation_integration_test(bounded_end.${mode} 90 test_bounded_end.sh ${mode})
endforeach()
# --pace 1 / 10: paced lockstep runs == formation_sim; bad --pace refused.
formation_integration_test(pace 90 test_pace.sh)
