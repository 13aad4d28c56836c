# Scenario files (YAML) and run directories (CSV, JSON): the I/O boundary
# shared by the simulator and every node.
file(GLOB FORMATION_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(formation_io STATIC ${FORMATION_IO_SOURCES})
target_include_directories(formation_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
# Threads: trajectory.csv is formatted on a writer thread (trajectory_writer.hpp).
target_link_libraries(formation_io PUBLIC formation_core Threads::Threads
                      PRIVATE yaml-cpp nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
# run_recorder.cpp: DefaultPlotter() names the source tree's tools/plot_run.py.
get_filename_component(FORMATION_IO_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
target_compile_definitions(formation_io PRIVATE FORMATION_SOURCE_DIR="${FORMATION_IO_SOURCE_ROOT}")
