# formation_sweep: parameter sweeps over the simulator core (docs/benchmarks.md).
add_executable(formation_sweep formation_sweep.cpp ensemble.cpp)
target_link_libraries(formation_sweep PRIVATE formation_io formation_core yaml-cpp CLI11::CLI11
                      nlohmann_json::nlohmann_json)
target_compile_definitions(formation_sweep PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(FORMATION_BUILD_TESTS)
  # This directory is added before the top level enables testing.
  enable_testing()
  add_test(NAME formation_sweep_grid
           COMMAND ${CMAKE_COMMAND} -E env /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep.py
                   $<TARGET_FILE:formation_sweep> ${PROJECT_SOURCE_DIR})
  set_tests_properties(formation_sweep_grid PROPERTIES TIMEOUT 60 LABELS sweep)
  # --shard K/N and merge: the merged results.csv (and heat map) byte for byte
  # the unsharded run's; the usage errors.
  add_test(NAME formation_sweep_shards
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep_shards.py
                   $<TARGET_FILE:formation_sweep> ${PROJECT_SOURCE_DIR})
  set_tests_properties(formation_sweep_shards PROPERTIES TIMEOUT 120 LABELS sweep)
  # formation_sweep ensemble, reduced (a few short runs): seed
  # reproducibility, draws within their declared ranges, the emitted
  # scenario reproduces its run in formation_sim, the report's tables.
  add_test(NAME formation_sweep_ensemble
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_ensemble.py
                   $<TARGET_FILE:formation_sweep> ${PROJECT_SOURCE_DIR} $<TARGET_FILE:formation_sim>)
  set_tests_properties(formation_sweep_ensemble PROPERTIES TIMEOUT 120 LABELS sweep)
  # launch_scripts/slurm_sweep.sh on a real single-node Slurm cluster the
  # test starts on loopback (slurm-wlm, munge; root): the array with sbatch,
  # the merge with a dependency, merged == unsharded (docs/slurm.md).
  add_test(NAME formation_sweep_slurm
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm_sweep.sh
                   $<TARGET_FILE:formation_sweep> ${PROJECT_SOURCE_DIR})
  set_tests_properties(formation_sweep_slurm PROPERTIES TIMEOUT 180 LABELS sweep
                       SKIP_RETURN_CODE 77)
endif()
