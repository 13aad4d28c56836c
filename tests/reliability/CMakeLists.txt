# Reliability and security tests (docs/faults.md, docs/security.md).
#   - tests/fuzz: fuzz targets, their corpus regression (g++) and a short
#     libFuzzer run (clang), label "fuzz";
#   - DDS Security (docs/security.md), label "security".
if(FORMATION_BUILD_FUZZ)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../fuzz ${CMAKE_CURRENT_BINARY_DIR}/fuzz)
endif()

add_executable(security_probe security_probe.cpp)
target_link_libraries(security_probe PRIVATE formation_transport)

# DDS Security (docs/security.md): security_material makes the certificates
# and signed documents once (fixture), the others use them. Each run picks
# its own DDS domain (formation_launch lock-domain); the lock keeps the timed
# runs away from the in-process transport tests.
set(FORMATION_SECURITY_DIR ${CMAKE_CURRENT_BINARY_DIR}/security)
foreach(mode material run intruders permissions)
  add_test(NAME security_${mode}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/security_test.sh ${mode})
  set_tests_properties(security_${mode} PROPERTIES
    LABELS "security"
    ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR};SOURCE_DIR=${PROJECT_SOURCE_DIR};SECURITY_DIR=${FORMATION_SECURITY_DIR}"
    SKIP_RETURN_CODE 77
    TIMEOUT 90)
  if(mode STREQUAL "material")
    set_tests_properties(security_${mode} PROPERTIES FIXTURES_SETUP formation_security)
  else()
    set_tests_properties(security_${mode} PROPERTIES FIXTURES_REQUIRED formation_security
      RESOURCE_LOCK formation_dds)
  endif()
endforeach()

# Fault tests (kill, freeze, restart, packet loss) and hostile-input tests
# (rogue publishers, floods), each in its own directory.
foreach(dir faults hostile)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
