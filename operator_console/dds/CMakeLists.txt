# cadre::console_dds: the console's DDS side (readers, writers, commands until acked). The ack and
# incarnation rules are the ones every sender shares (robot_bridge/core: cadre/bridge/sender.hpp).
cadre_add_library(NAME console_dds SRCS src/console_node.cpp
  PUBLIC_DEPS cadre::console_core PRIVATE_DEPS cadre::bridge_core cadre::reorg_dds cadre::dds cadre::idl fmt::fmt)
