# The fuzzers: a CMake project of its own, configured by
# tests/fuzz/run_fuzzers.sh with clang (the main build uses g++). It compiles
# the code under test from the source tree (core, io, the message
# conversions and validators, the generated message types) with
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

set(SANITIZERS address,undefined)
# Same floating-point code as the main build (-ffp-contract=off); UB aborts.
add_compile_options(-gline-tables-only -O1 -fno-omit-frame-pointer -ffp-contract=off
                    -fsanitize=fuzzer-no-link,${SANITIZERS} -fno-sanitize-recover=undefined)
add_link_options(-fsanitize=${SANITIZERS})

idlc_generate(TARGET fuzz_msgs_idl FILES ${FORMATION_ROOT}/idl/formation.idl
  WARNINGS no-implicit-extensibility)
get_target_property(FUZZ_MSGS_SOURCES fuzz_msgs_idl INTERFACE_SOURCES)
add_library(fuzz_msgs STATIC ${FUZZ_MSGS_SOURCES})
add_dependencies(fuzz_msgs fuzz_msgs_idl_generate)
target_include_directories(fuzz_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(fuzz_msgs PUBLIC CycloneDDS::ddsc)

file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${FORMATION_ROOT}/core/src/*.cpp)
file(GLOB IO_SOURCES CONFIGURE_DEPENDS ${FORMATION_ROOT}/io/src/*.cpp)
add_library(fuzz_under_test STATIC
  ${CORE_SOURCES} ${IO_SOURCES}
  ${FORMATION_ROOT}/transport/protocol/src/convert.cpp
  ${FORMATION_ROOT}/transport/protocol/src/hostile.cpp  # WorldTickCheck (relayed states)
  ${FORMATION_ROOT}/transport/protocol/src/rejection_log.cpp
  ${FORMATION_ROOT}/transport/dds/src/endpoint.cpp  # the matched-endpoint listing (hostile.cpp)
  ${FORMATION_ROOT}/transport/dds/src/error.cpp
  ${FUZZ_DIR}/fuzz_support.cpp)
# One translation unit per directory: the Eigen and yaml-cpp headers are
# parsed once instead of once per file (the instrumented build is slow).
set_target_properties(fuzz_under_test PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE BATCH UNITY_BUILD_BATCH_SIZE 8)
target_include_directories(fuzz_under_test PUBLIC
  ${FORMATION_ROOT}/core/include ${FORMATION_ROOT}/io/include ${FORMATION_ROOT}/transport/dds/include ${FORMATION_ROOT}/transport/protocol/include ${FUZZ_DIR})
target_link_libraries(fuzz_under_test PUBLIC fuzz_msgs Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json spdlog::spdlog
  CycloneDDS::ddsc)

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
