add_executable(formation_sim formation_sim.cpp)
target_link_libraries(formation_sim PRIVATE formation_io formation_core CLI11::CLI11)
target_compile_definitions(formation_sim PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
