# reorg_bench: the reorganizer at IED-like sizes (services/reorg/README.md has the table).
add_executable(reorg_bench ${CMAKE_CURRENT_SOURCE_DIR}/reorg_bench.cpp)
target_link_libraries(reorg_bench PRIVATE cadre::reorg_core benchmark::benchmark)
cadre_apply_flags(reorg_bench)
