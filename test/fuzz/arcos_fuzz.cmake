# arcos_fuzz: libFuzzer over the ARCOS streaming decoder, the packet parsers and the handshake.
# Configure a separate build with clang (as config_fuzz.cmake says):
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DCADRE_BUILD_FUZZERS=ON \
#     -DCADRE_BUILD_TESTING=OFF -DCADRE_BUILD_BENCHMARKS=OFF
#   cmake --build build-fuzz --target arcos_fuzz
#   mkdir -p /tmp/arcos-corpus && build-fuzz/test/fuzz/arcos_fuzz -max_total_time=60 /tmp/arcos-corpus
# Like config_fuzz it compiles its own copy of the pure codec sources (no transports, no Eigen)
# with coverage, ASan and UBSan; clang 14 gets compat/expected for cadre::Result.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "arcos_fuzz needs clang (libFuzzer); skipped with ${CMAKE_CXX_COMPILER_ID}")
  return()
endif()

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS -std=c++2b)
check_cxx_source_compiles("#include <expected>
int main() { std::expected<int, int> e{1}; return *e - 1; }" CADRE_HAVE_STD_EXPECTED)
unset(CMAKE_REQUIRED_FLAGS)

set(_arcos ${PROJECT_SOURCE_DIR}/robot_bridge/drivers/arcos)
add_executable(arcos_fuzz
  ${CMAKE_CURRENT_SOURCE_DIR}/arcos_fuzz.cpp
  ${_arcos}/src/packet.cpp
  ${_arcos}/src/commands.cpp
  ${_arcos}/src/sip.cpp
  ${_arcos}/src/robot_params.cpp
  ${_arcos}/src/connection.cpp
  ${PROJECT_SOURCE_DIR}/services/common/src/error.cpp)
if(NOT CADRE_HAVE_STD_EXPECTED)
  target_include_directories(arcos_fuzz SYSTEM BEFORE PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/compat)
endif()
target_include_directories(arcos_fuzz PRIVATE ${_arcos}/include ${PROJECT_SOURCE_DIR}/services/common/include)
target_link_libraries(arcos_fuzz PRIVATE fmt::fmt)
cadre_apply_flags(arcos_fuzz)
target_compile_options(arcos_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                                          -fno-omit-frame-pointer)
target_link_options(arcos_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
