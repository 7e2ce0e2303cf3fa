# cadre-console: the operator's terminal (interactive with GNU readline, or --exec / --script).
find_package(PkgConfig REQUIRED)
pkg_check_modules(READLINE IMPORTED_TARGET readline)
if(READLINE_FOUND)
  set(_readline PkgConfig::READLINE)
else()
  find_library(READLINE_LIBRARY readline REQUIRED)
  set(_readline ${READLINE_LIBRARY})
endif()
cadre_add_executable(NAME cadre-console SRCS main.cpp src/session.cpp src/interactive.cpp
  DEPS cadre::console_dds cadre::console_core CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json ${_readline})
target_include_directories(cadre-console PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The organization file when --org is not given (the IED organization of this source tree).
target_compile_definitions(cadre-console PRIVATE
  CADRE_DEFAULT_ORG="${PROJECT_SOURCE_DIR}/config/organizations/ied.yaml")
