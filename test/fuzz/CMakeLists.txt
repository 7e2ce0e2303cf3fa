# libFuzzer targets (configure with CC=clang-14 CXX=clang++-14 -DCADRE_BUILD_FUZZERS=ON).
include(${CMAKE_CURRENT_SOURCE_DIR}/config_fuzz.cmake OPTIONAL)
foreach(part arcos can console)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${part}_fuzz.cmake OPTIONAL)
endforeach()
