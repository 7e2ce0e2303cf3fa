# command_binary_bench: the command codec's binary and JSON formats side by side (services/reorg/README.md).
add_executable(command_binary_bench ${CMAKE_CURRENT_SOURCE_DIR}/command_binary_bench.cpp)
target_link_libraries(command_binary_bench PRIVATE cadre::reorg_core benchmark::benchmark fmt::fmt)
cadre_apply_flags(command_binary_bench)
