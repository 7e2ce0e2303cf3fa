# cadre::console_dds: the console's DDS side (readers, writers, commands until acked).
cadre_add_library(NAME console_dds SRCS src/console_node.cpp
  PUBLIC_DEPS cadre::console_core PRIVATE_DEPS cadre::reorg_dds cadre::dds cadre::idl fmt::fmt)
