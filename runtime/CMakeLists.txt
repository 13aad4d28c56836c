# formation_runtime: what every node process shares, above the protocol
# (formation_transport) and beside the node logic (formation_nodes): the
# exit-code ladder, the listener loop of a lockstep node, the common
# command-line options (CLI11), logging (spdlog), SIGINT/SIGTERM through a
# signalfd, and the protocol's timing constants. Linked by the node
# programs and formation_spy.
add_library(formation_runtime STATIC src/node_runtime.cpp)
target_include_directories(formation_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(formation_runtime PUBLIC formation_transport CLI11::CLI11 spdlog::spdlog)
target_compile_features(formation_runtime PUBLIC cxx_std_20)
