# console_fuzz: libFuzzer over the console's command parser (parse_command, split_commands).
# Configure a separate build with clang (as config_fuzz.cmake says):
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DCADRE_BUILD_FUZZERS=ON \
#     -DCADRE_BUILD_TESTING=OFF -DCADRE_BUILD_BENCHMARKS=OFF
#   cmake --build build-fuzz --target console_fuzz
#   mkdir -p /tmp/console-corpus && build-fuzz/test/fuzz/console_fuzz -max_total_time=60 /tmp/console-corpus
# It compiles its own copy of the parser (command.cpp needs only value.hpp's types, common's
# error.cpp and fmt) with coverage, ASan and UBSan; clang 14 gets compat/expected.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "console_fuzz needs clang (libFuzzer); skipped with ${CMAKE_CXX_COMPILER_ID}")
  return()
endif()

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS -std=c++2b)
check_cxx_source_compiles("#include <expected>
int main() { std::expected<int, int> e{1}; return *e - 1; }" CADRE_HAVE_STD_EXPECTED)
unset(CMAKE_REQUIRED_FLAGS)

add_executable(console_fuzz
  ${CMAKE_CURRENT_SOURCE_DIR}/console_fuzz.cpp
  ${PROJECT_SOURCE_DIR}/operator_console/core/src/command.cpp
  ${PROJECT_SOURCE_DIR}/services/common/src/error.cpp)
if(NOT CADRE_HAVE_STD_EXPECTED)
  target_include_directories(console_fuzz SYSTEM BEFORE PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/compat)
endif()
target_include_directories(console_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/operator_console/core/include
  ${PROJECT_SOURCE_DIR}/services/reorg/core/include ${PROJECT_SOURCE_DIR}/services/common/include)
target_link_libraries(console_fuzz PRIVATE fmt::fmt)
cadre_apply_flags(console_fuzz)
target_compile_options(console_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                                            -fno-omit-frame-pointer)
target_link_options(console_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
