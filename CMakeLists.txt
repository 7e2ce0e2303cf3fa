# cadre: runtime models (GMoDS + OMACS) for self-reorganizing robot teams.
cmake_minimum_required(VERSION 3.25)
# RelWithDebInfo with line tables only (-g1): backtraces, perf's DWARF call graphs and sanitizer
# reports keep file:line, and a clean build compiles about a third faster than with -g
# (test/unit/reorganizer_test.cpp: 13.8 s against 20.8 s). Set before project() so a cache value
# given on the command line still wins.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING "C++ flags for RelWithDebInfo")
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING "C flags for RelWithDebInfo")
project(cadre VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 23)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(CADRE_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
set(CADRE_SANITIZER "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
option(CADRE_BUILD_TESTING "Build the tests" ON)
option(CADRE_BUILD_BENCHMARKS "Build the benchmarks in test/bench" ON)
option(CADRE_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)

# --- the one house helper: warnings, sanitizers, cadre:: aliases -----------------------------
set(CADRE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
                   -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual)

function(cadre_apply_flags target)
  target_compile_options(${target} PRIVATE ${CADRE_WARNINGS})
  if(CADRE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(CADRE_SANITIZER)
    # -O1 -g1 (line tables) after the build type's flags: under the sanitizers it compiles 2.2 times
    # faster than -O2 -g (test/unit/plan_test.cpp: 27 s against 61 s) and reports keep file:line;
    # -UNDEBUG runs the core's debug-only invariant checks in the sanitizer pass as well.
    target_compile_options(${target} PRIVATE -O1 -g1 -UNDEBUG
                                             -fsanitize=${CADRE_SANITIZER} -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=${CADRE_SANITIZER})
  endif()
endfunction()

# cadre_add_library(NAME n SRCS ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...]) -> target cadre_n, alias cadre::n
function(cadre_add_library)
  cmake_parse_arguments(A "" "NAME" "SRCS;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(cadre_${A_NAME} ${A_SRCS})
  add_library(cadre::${A_NAME} ALIAS cadre_${A_NAME})
  target_include_directories(cadre_${A_NAME} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(cadre_${A_NAME} PUBLIC ${A_PUBLIC_DEPS} PRIVATE ${A_PRIVATE_DEPS})
  cadre_apply_flags(cadre_${A_NAME})
endfunction()

# cadre_add_executable(NAME n SRCS ... DEPS ...) -> program n, installed
function(cadre_add_executable)
  cmake_parse_arguments(A "" "NAME" "SRCS;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SRCS})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS})
  cadre_apply_flags(${A_NAME})
  install(TARGETS ${A_NAME} RUNTIME DESTINATION bin)
endfunction()

# cadre_add_test(NAME n SRCS ... DEPS ... LABELS ... [TIMEOUT s]) -> GoogleTest binary under CTest
function(cadre_add_test)
  # RUN_SERIAL: CTest runs the test alone (a whole team in simulation needs the machine's cores).
  cmake_parse_arguments(A "RUN_SERIAL" "NAME;TIMEOUT" "SRCS;DEPS;LABELS" ${ARGN})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 120)
  endif()
  set(serial "")
  if(A_RUN_SERIAL)
    set(serial RUN_SERIAL TRUE)
  endif()
  add_executable(${A_NAME} ${A_SRCS})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${A_NAME} PRIVATE CADRE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  cadre_apply_flags(${A_NAME})
  gtest_discover_tests(${A_NAME} PROPERTIES LABELS "${A_LABELS}" TIMEOUT ${A_TIMEOUT} ${serial}
                       DISCOVERY_TIMEOUT 60)
  # One target per label (cadre_unit_tests, ...), so that a pass over one tier builds only it.
  foreach(label ${A_LABELS})
    if(NOT TARGET cadre_${label}_tests)
      add_custom_target(cadre_${label}_tests)
    endif()
    add_dependencies(cadre_${label}_tests ${A_NAME})
  endforeach()
endfunction()

# --- third-party packages (all Debian 12) ----------------------------------------------------
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CycloneDDS 0.10 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)   # robot_bridge: poses, odometry, coverage paths
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)  # robot_bridge/drivers/camera
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(LEMON REQUIRED IMPORTED_TARGET lemon)
pkg_check_modules(RAFT REQUIRED IMPORTED_TARGET raft)   # libraft 0.15: services/reorg/raft
find_library(GLPK_LIBRARY glpk REQUIRED)
find_path(GLPK_INCLUDE_DIR glpk.h REQUIRED)
add_library(cadre_glpk INTERFACE)
target_link_libraries(cadre_glpk INTERFACE ${GLPK_LIBRARY})
target_include_directories(cadre_glpk SYSTEM INTERFACE ${GLPK_INCLUDE_DIR})
add_library(cadre::glpk ALIAS cadre_glpk)

if(CADRE_BUILD_TESTING)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# --- components, in dependency order ---------------------------------------------------------
add_subdirectory(idl)
add_subdirectory(services)
add_subdirectory(robot_bridge)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/operator_console/CMakeLists.txt)
  add_subdirectory(operator_console)
endif()
if(CADRE_BUILD_TESTING OR CADRE_BUILD_BENCHMARKS OR CADRE_BUILD_FUZZERS)
  add_subdirectory(test)
endif()
