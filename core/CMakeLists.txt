# The core library: every law of the paper as plain functions of
# (parameters, state). No DDS, no threads, no I/O.
file(GLOB FORMATION_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(formation_core STATIC ${FORMATION_CORE_SOURCES})
target_include_directories(formation_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(formation_core PUBLIC Eigen3::Eigen)

# White-box tests of the core's internal headers (src/repulsion.hpp: the SIMD
# lane functions): link this instead of adding core/src to an include path.
add_library(formation_core_internals INTERFACE)
target_include_directories(formation_core_internals INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(formation_core_internals INTERFACE formation_core)

# The same library compiled position-independent, for installation
# (find_package(formation CONFIG) -> formation::core): a law plugin is a
# shared library and links it. The programs keep the library above, so
# their code (and trajectories) do not depend on the installed variant.
add_library(formation_core_pic STATIC ${FORMATION_CORE_SOURCES})
set_target_properties(formation_core_pic PROPERTIES POSITION_INDEPENDENT_CODE ON
                      EXPORT_NAME core)
target_include_directories(formation_core_pic PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(formation_core_pic PUBLIC Eigen3::Eigen)
add_library(formation::core ALIAS formation_core_pic)

include(GNUInstallDirs)
install(TARGETS formation_core_pic EXPORT formationTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/formation
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
