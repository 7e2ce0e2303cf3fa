# libFuzzer targets. Configure a separate build with clang:
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DCADRE_BUILD_FUZZERS=ON \
#     -DCADRE_BUILD_TESTING=OFF -DCADRE_BUILD_BENCHMARKS=OFF
#   cmake --build build-fuzz --target config_fuzz     # or arcos_fuzz, can_fuzz, console_fuzz
#   mkdir -p /tmp/corpus && build-fuzz/test/fuzz/config_fuzz -max_total_time=60 /tmp/corpus
# Each target compiles its own copy of the code it exercises with coverage, ASan and UBSan,
# instead of linking the project's libraries: the rest need not build with clang 14 (it uses
# C++23 that clang 14 lacks) and no other target's flags change.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "the fuzz targets need clang (libFuzzer); skipped with ${CMAKE_CXX_COMPILER_ID}")
  return()
endif()

# clang 14 cannot use libstdc++ 12's std::expected (cadre::Result); compat/expected stands in.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS -std=c++2b)
check_cxx_source_compiles("#include <expected>
int main() { std::expected<int, int> e{1}; return *e - 1; }" CADRE_HAVE_STD_EXPECTED)
unset(CMAKE_REQUIRED_FLAGS)

# cadre_add_fuzzer(NAME n SRCS ... INCLUDES ... [LIBS ...]): NAME.cpp here + SRCS, with
# services/common's error.cpp and include folder, fmt, and the fuzzing and sanitizer flags.
function(cadre_add_fuzzer)
  cmake_parse_arguments(F "" "NAME" "SRCS;INCLUDES;LIBS" ${ARGN})
  add_executable(${F_NAME} ${CMAKE_CURRENT_SOURCE_DIR}/${F_NAME}.cpp ${F_SRCS}
                           ${PROJECT_SOURCE_DIR}/services/common/src/error.cpp)
  if(NOT CADRE_HAVE_STD_EXPECTED)
    target_include_directories(${F_NAME} SYSTEM BEFORE PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/compat)
  endif()
  target_include_directories(${F_NAME} PRIVATE ${F_INCLUDES} ${PROJECT_SOURCE_DIR}/services/common/include)
  target_link_libraries(${F_NAME} PRIVATE fmt::fmt ${F_LIBS})
  cadre_apply_flags(${F_NAME})
  target_compile_options(${F_NAME} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                                           -fno-omit-frame-pointer)
  target_link_options(${F_NAME} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

foreach(part config arcos can console)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${part}_fuzz.cmake OPTIONAL)
endforeach()
include(${CMAKE_CURRENT_SOURCE_DIR}/raft_fuzz.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/command_fuzz.cmake OPTIONAL)
