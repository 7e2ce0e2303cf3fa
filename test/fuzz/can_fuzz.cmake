# can_fuzz: libFuzzer over the can-utils text parser, the CANopen/PDO decoders and PayloadBus's
# frame handling. Configure a separate build with clang:
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-can-fuzz -G Ninja -DCADRE_BUILD_FUZZERS=ON \
#     -DCADRE_BUILD_TESTING=OFF -DCADRE_BUILD_BENCHMARKS=OFF
#   ninja -C build-can-fuzz can_fuzz
#   mkdir -p /tmp/can-corpus && build-can-fuzz/test/fuzz/can_fuzz -max_total_time=60 /tmp/can-corpus
# Like config_fuzz, it compiles its own copy of the sources (with coverage, ASan and UBSan)
# instead of linking cadre::can, so no other target's flags change.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "can_fuzz needs clang (libFuzzer); skipped with ${CMAKE_CXX_COMPILER_ID}")
  return()
endif()

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS -std=c++2b)
check_cxx_source_compiles("#include <expected>
int main() { std::expected<int, int> e{1}; return *e - 1; }" CADRE_HAVE_STD_EXPECTED)
unset(CMAKE_REQUIRED_FLAGS)

set(_can ${PROJECT_SOURCE_DIR}/robot_bridge/drivers/can)
add_executable(can_fuzz
  ${CMAKE_CURRENT_SOURCE_DIR}/can_fuzz.cpp
  ${_can}/src/frame.cpp
  ${_can}/src/text_format.cpp
  ${_can}/src/canopen.cpp
  ${_can}/src/payload_objects.cpp
  ${_can}/src/payload_bus.cpp
  ${PROJECT_SOURCE_DIR}/services/common/src/error.cpp)
if(NOT CADRE_HAVE_STD_EXPECTED)
  target_include_directories(can_fuzz SYSTEM BEFORE PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/compat)
endif()
target_include_directories(can_fuzz PRIVATE ${_can}/include ${PROJECT_SOURCE_DIR}/services/common/include)
target_link_libraries(can_fuzz PRIVATE fmt::fmt)
cadre_apply_flags(can_fuzz)
target_compile_options(can_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                                        -fno-omit-frame-pointer)
target_link_options(can_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
