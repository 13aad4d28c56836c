# Fuzz targets (tests/fuzz/README.md), main-build part (g++):
#   - fuzz_<target>_regress: each target with regress_main.cpp, run over its
#     corpus by the ctest tests fuzz_corpus_<target> (no clang needed);
#   - fuzz_libfuzzer: run_fuzzers.sh builds the same targets with clang and
#     -fsanitize=fuzzer,address,undefined in a separate CMake build
#     (tests/fuzz/clang/), runs the corpus regression again under ASan and
#     UBSan (the g++ one catches crashes only) and fuzzes each target for a
#     few seconds; skipped (77) without clang or libFuzzer, a failure with
#     FORMATION_REQUIRE_ALL=1 (tests/prerequisites.sh);
#   - fuzz_make_seeds: writes the message seeds of the corpus (a tool).
# Added by tests/reliability/CMakeLists.txt (DDS builds only: the message
# targets deserialize through Cyclone).
set(FORMATION_FUZZ_TARGETS scenario world_tick robot_output obstacles mission ready number_format)
set(FORMATION_FUZZ_TARGETS ${FORMATION_FUZZ_TARGETS} PARENT_SCOPE)

add_library(formation_fuzz_support STATIC fuzz_support.cpp)
target_include_directories(formation_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(formation_fuzz_support PUBLIC formation_transport formation_io formation_core)

# The corpus runner, compiled once for every target.
add_library(formation_fuzz_regress_main OBJECT regress_main.cpp)
target_link_libraries(formation_fuzz_regress_main PRIVATE formation_fuzz_support)
foreach(t IN LISTS FORMATION_FUZZ_TARGETS)
  add_executable(fuzz_${t}_regress fuzz_${t}.cpp $<TARGET_OBJECTS:formation_fuzz_regress_main>)
  target_link_libraries(fuzz_${t}_regress PRIVATE formation_fuzz_support)
  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  if(t STREQUAL "scenario")
    list(APPEND inputs ${PROJECT_SOURCE_DIR}/scenarios)  # every scenario of the project, as it is now
  endif()
  add_test(NAME fuzz_corpus_${t} COMMAND fuzz_${t}_regress ${inputs})
  set_tests_properties(fuzz_corpus_${t} PROPERTIES LABELS "fuzz" TIMEOUT 60)
endforeach()

add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE formation_fuzz_support)

# Inputs that fail a target because of a bug outside tests/ (README.md,
# "Findings"): fuzz_finding_<target>_<input> passes while the input still
# reproduces its finding and fails once the bug is fixed, asking for the
# input to be moved into corpus/<target>/ (and its KnownFinding guard removed).
file(GLOB FORMATION_FUZZ_FINDINGS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/findings/*/*)
foreach(f IN LISTS FORMATION_FUZZ_FINDINGS)
  get_filename_component(dir ${f} DIRECTORY)
  get_filename_component(t ${dir} NAME)
  get_filename_component(n ${f} NAME_WE)
  if(t IN_LIST FORMATION_FUZZ_TARGETS)
    add_test(NAME fuzz_finding_${t}_${n} COMMAND fuzz_${t}_regress --expect-finding ${f})
    set_tests_properties(fuzz_finding_${t}_${n} PROPERTIES LABELS "fuzz;finding" TIMEOUT 60)
  endif()
endforeach()

# Short libFuzzer run of every target (FUZZ_SECONDS each, default 3) in
# <build>/fuzz-clang; the first run also builds it (about a minute on two
# cores, up to 4 min on a loaded one), later runs rebuild only what changed
# (about 25 s in all). ctest -E fuzz_libfuzzer leaves it out.
add_test(NAME fuzz_libfuzzer
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzers.sh ${CMAKE_BINARY_DIR}/fuzz-clang)
# COST (here and at the other long tests: typical seconds on two cores) makes
# ctest start the long tests first even on a fresh clone, which has no timing
# history: started last, this one (a whole instrumented build there) was the
# tail of the run. 70, below the 80 of scale.netns_relay_192: ctest starts
# the fixture security_material first whatever the costs, and the second
# slot goes to the first test of the timed chain (the run's longest path);
# the fuzz build takes the fixture's slot 8 s later (it builds at a lower
# priority, run_fuzzers.sh, and is not on the longest path).
set_tests_properties(fuzz_libfuzzer PROPERTIES LABELS "fuzz" SKIP_RETURN_CODE 77 TIMEOUT 900 COST 70)
