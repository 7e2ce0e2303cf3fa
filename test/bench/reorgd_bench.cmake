# reorgd_bench: the replicated service (on Raft) as processes (agent loss, leader loss, commit latency, throughput,
# memory, ddsperf floor, etcd peer); reorgd_load: its load generator. A harness, not a ctest test
# (test/bench/README.md; dated numbers in test/bench/results/).
add_executable(reorgd_load ${CMAKE_CURRENT_SOURCE_DIR}/reorgd_load.cpp)
target_link_libraries(reorgd_load PRIVATE cadre::reorg_dds cadre::dds cadre::idl fmt::fmt)
cadre_apply_flags(reorgd_load)

add_executable(reorgd_bench ${CMAKE_CURRENT_SOURCE_DIR}/reorgd_bench.cpp)
target_link_libraries(reorgd_bench PRIVATE cadre::testing fmt::fmt)
target_compile_definitions(reorgd_bench PRIVATE
  CADRE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CADRE_REORGD="$<TARGET_FILE:cadre-reorgd>"
  CADRE_TEST_AGENT="$<TARGET_FILE:cadre-test-agent>"
  CADRE_REORGD_LOAD="$<TARGET_FILE:reorgd_load>")
cadre_apply_flags(reorgd_bench)
add_dependencies(reorgd_bench cadre-reorgd cadre-test-agent reorgd_load)
