# cadre::reorg_dds: the reorganization service's DDS adapter. For now only the wire mapping
# (core types <-> generated IDL types, validated); see README.md.
cadre_add_library(NAME reorg_dds
  SRCS src/mapping.cpp
  PUBLIC_DEPS cadre::reorg_core cadre::dds cadre::idl)
include(${CMAKE_CURRENT_SOURCE_DIR}/node.cmake)
