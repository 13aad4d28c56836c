# The fuzzers: a CMake project of its own, configured by
# tests/fuzz/run_fuzzers.sh with clang (the main build uses g++). It builds
# the libraries under test (formation_core, formation_io, formation_msgs,
# formation_transport with formation_dds) from their own CMakeLists.txt with
# -fsanitize=fuzzer-no-link,address,undefined, and links every target of
# tests/fuzz with -fsanitize=fuzzer,address,undefined. Cyclone itself
# (Debian's libddsc) is not instrumented: a memory error inside it shows up
# only if it crashes.
cmake_minimum_required(VERSION 3.25)
project(formation_fuzzers C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzzers need clang (got ${CMAKE_CXX_COMPILER_ID})")
endif()

get_filename_component(FORMATION_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)
set(FUZZ_DIR ${FORMATION_ROOT}/tests/fuzz)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)

set(SANITIZERS address,undefined)
# Same floating-point code as the main build (-ffp-contract=off); UB aborts.
add_compile_options(-gline-tables-only -O1 -fno-omit-frame-pointer -ffp-contract=off
                    -fsanitize=fuzzer-no-link,${SANITIZERS} -fno-sanitize-recover=undefined)
add_link_options(-fsanitize=${SANITIZERS})

# The code under test is the project's own libraries, built here from their
# own CMakeLists.txt (so with their own source lists: a file added to or
# moved between them is fuzzed without a change here), instrumented by the
# options above. EXCLUDE_FROM_ALL: only what the targets link is built.
# One translation unit per batch of files: the Eigen and yaml-cpp headers are
# parsed once per batch instead of once per file (the instrumented build is slow).
set(CMAKE_UNITY_BUILD ON)
set(CMAKE_UNITY_BUILD_MODE BATCH)
set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
foreach(dir core io idl transport)
  add_subdirectory(${FORMATION_ROOT}/${dir} ${CMAKE_CURRENT_BINARY_DIR}/${dir} EXCLUDE_FROM_ALL)
endforeach()
add_library(fuzz_under_test STATIC ${FUZZ_DIR}/fuzz_support.cpp)
target_include_directories(fuzz_under_test PUBLIC ${FUZZ_DIR})
target_link_libraries(fuzz_under_test PUBLIC formation_transport formation_io formation_core)

# The corpus regression runner of the main build (regress_main.cpp), here
# with ASan and UBSan: run_fuzzers.sh runs fuzz_<target>_regress over the
# corpus and the findings, so memory errors and undefined behaviour that do
# not crash the g++ build are caught too. Each target is compiled once
# (an object library) for both executables.
add_library(fuzz_regress_main OBJECT ${FUZZ_DIR}/regress_main.cpp)
foreach(t scenario world_tick robot_output obstacles mission ready number_format)
  add_library(fuzz_${t}_target OBJECT ${FUZZ_DIR}/fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t}_target PUBLIC fuzz_under_test)
  add_executable(fuzz_${t} $<TARGET_OBJECTS:fuzz_${t}_target>)
  target_link_libraries(fuzz_${t} PRIVATE fuzz_under_test)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  add_executable(fuzz_${t}_regress $<TARGET_OBJECTS:fuzz_${t}_target> $<TARGET_OBJECTS:fuzz_regress_main>)
  target_link_libraries(fuzz_${t}_regress PRIVATE fuzz_under_test)
endforeach()
