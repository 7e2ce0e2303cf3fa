# Programs of the reorganization service. main.cpp files stay short: flags, load, wire, run.
cadre_add_executable(NAME cadre-plan SRCS plan_main.cpp DEPS cadre::reorg_plan CLI11::CLI11)
# cadre-reorgd needs cadre::reorg_node (services/reorg/dds/node.cmake). It is defined at the end of
# the top directory, so it does not depend on the order of add_subdirectory, and is skipped (with a
# message) while services/reorg/dds is not part of the build.
function(cadre_add_reorgd)
  if(TARGET cadre::reorg_node)
    cadre_add_executable(NAME cadre-reorgd SRCS ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/reorgd_main.cpp
      DEPS cadre::reorg_node cadre::reorg_config CLI11::CLI11 PkgConfig::SYSTEMD)
  else()
    message(STATUS "cadre-reorgd skipped: cadre::reorg_node (services/reorg/dds) is not in the build")
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL cadre_add_reorgd)
