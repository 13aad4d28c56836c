# The core library: every law of the paper as plain functions of
# (parameters, state). No DDS, no threads, no I/O.
file(GLOB FORMATION_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(formation_core STATIC ${FORMATION_CORE_SOURCES})
target_include_directories(formation_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(formation_core PUBLIC Eigen3::Eigen)
