# Benchmarks: Google Benchmark binaries, never run as pass/fail tests.
find_package(benchmark REQUIRED)
include(${CMAKE_CURRENT_SOURCE_DIR}/reorg_bench.cmake OPTIONAL)
foreach(part reorgd camera one_role)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${part}_bench.cmake OPTIONAL)
endforeach()
