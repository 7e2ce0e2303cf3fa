# System test of cadre-console: cadre-reorgd, cadre-test-agent robots and the console, driven
# through a pseudo-terminal (interactive) and with --exec (batch). Label `system`.
# Included from test/system/CMakeLists.txt: include(${CMAKE_CURRENT_SOURCE_DIR}/console.cmake)
cadre_add_test(NAME console_system_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/console_system_test.cpp
  DEPS cadre::testing fmt::fmt
  LABELS system
  TIMEOUT 180)
target_compile_definitions(console_system_test PRIVATE
  CADRE_REORGD="$<TARGET_FILE:cadre-reorgd>"
  CADRE_TEST_AGENT="$<TARGET_FILE:cadre-test-agent>"
  CADRE_CONSOLE="$<TARGET_FILE:cadre-console>")
add_dependencies(console_system_test cadre-reorgd cadre-test-agent cadre-console)
