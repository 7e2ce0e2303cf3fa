# config_fuzz: libFuzzer over parse_organization / parse_team / parse_scenario.
# Configure a separate build with clang:
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DCADRE_BUILD_FUZZERS=ON \
#     -DCADRE_BUILD_TESTING=OFF -DCADRE_BUILD_BENCHMARKS=OFF
#   cmake --build build-fuzz --target config_fuzz
#   mkdir -p /tmp/config-corpus && build-fuzz/test/fuzz/config_fuzz -dict=test/fuzz/config_fuzz.dict \
#     -max_total_time=120 /tmp/config-corpus test/fuzz/corpus/config
#
# The target compiles its own copy of the code it exercises (the loader, and of the core only
# what the loader calls: values, the goal model, validate, the organization) with coverage,
# ASan and UBSan, instead of linking cadre::reorg_core. So the rest of the core need not build
# with clang 14 (it uses C++23 that clang 14 lacks) and no other target's flags change.
# yaml-cpp is Debian's build: its crashes and hangs are caught, its memory errors only by
# ASan's allocator checks.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "config_fuzz needs clang (libFuzzer); skipped with ${CMAKE_CXX_COMPILER_ID}")
  return()
endif()

# clang 14 cannot use libstdc++ 12's std::expected (cadre::Result); compat/expected stands in.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS -std=c++2b)
check_cxx_source_compiles("#include <expected>
int main() { std::expected<int, int> e{1}; return *e - 1; }" CADRE_HAVE_STD_EXPECTED)
unset(CMAKE_REQUIRED_FLAGS)

set(_src ${PROJECT_SOURCE_DIR}/services)
add_executable(config_fuzz
  ${CMAKE_CURRENT_SOURCE_DIR}/config_fuzz.cpp
  ${_src}/reorg/config/src/reader.cpp
  ${_src}/reorg/config/src/organization_loader.cpp
  ${_src}/reorg/config/src/team_loader.cpp
  ${_src}/reorg/config/src/scenario_loader.cpp
  ${_src}/reorg/core/src/value.cpp
  ${_src}/reorg/core/src/goal_model.cpp
  ${_src}/reorg/core/src/validate.cpp
  ${_src}/reorg/core/src/organization.cpp
  ${_src}/common/src/error.cpp)
if(NOT CADRE_HAVE_STD_EXPECTED)
  target_include_directories(config_fuzz SYSTEM BEFORE PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/compat)
endif()
target_include_directories(config_fuzz PRIVATE
  ${_src}/reorg/config/include ${_src}/reorg/core/include ${_src}/common/include)
target_link_libraries(config_fuzz PRIVATE fmt::fmt yaml-cpp)
target_compile_definitions(config_fuzz PRIVATE CADRE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cadre_apply_flags(config_fuzz)
target_compile_options(config_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                                           -fno-omit-frame-pointer)
target_link_options(config_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
