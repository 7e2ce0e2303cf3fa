# Benchmarks: Google Benchmark binaries, never run as pass/fail tests.
find_package(benchmark REQUIRED)
include(${CMAKE_CURRENT_SOURCE_DIR}/reorg_bench.cmake OPTIONAL)
foreach(part reorgd camera one_role command_codec command_binary)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${part}_bench.cmake OPTIONAL)
endforeach()
# The bridge's navigation planner (nav_bench.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/nav_bench.cmake OPTIONAL)
