# cadre::idl: the generated C types and topic descriptors of every cadre topic (see README.md).
#
# idlc_generate makes an INTERFACE library whose sources every consumer would compile again, and
# the generated .c is C99 that does not compile as C++. So the .c files are compiled once, as C,
# into one STATIC library; consumers link cadre::idl and include "cadre/<file>.h".
set(CADRE_IDL_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/cadre/common.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/cadre/agents.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/cadre/events.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/cadre/goals.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/cadre/objects.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/cadre/commands.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/cadre/replicas.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/cadre/raft.idl)

idlc_generate(TARGET cadre_idl_generated
  FILES ${CADRE_IDL_FILES}
  BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}
  FEATURES case-sensitive)

get_target_property(CADRE_IDL_GENERATED_SOURCES cadre_idl_generated INTERFACE_SOURCES)

add_library(cadre_idl STATIC ${CADRE_IDL_GENERATED_SOURCES})
add_library(cadre::idl ALIAS cadre_idl)
add_dependencies(cadre_idl cadre_idl_generated_generate)
set_target_properties(cadre_idl PROPERTIES
  LINKER_LANGUAGE C C_STANDARD 11 C_STANDARD_REQUIRED ON POSITION_INDEPENDENT_CODE ON)
# SYSTEM: the generated headers are not ours to keep warning-free under -Wold-style-cast etc.
target_include_directories(cadre_idl SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(cadre_idl PUBLIC CycloneDDS::ddsc)
if(CADRE_SANITIZER)
  target_compile_options(cadre_idl PRIVATE -fsanitize=${CADRE_SANITIZER} -fno-omit-frame-pointer)
endif()
