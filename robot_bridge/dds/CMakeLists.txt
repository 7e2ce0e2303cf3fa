# cadre::bridge_dds: a robot's presence on DDS (AgentLink). Used by cadre-bridge and cadre-test-agent.
# The ack and term rules are the bridge core's (cadre/bridge/sender.hpp).
cadre_add_library(NAME bridge_dds SRCS src/agent_link.cpp
  PUBLIC_DEPS cadre::common cadre::bridge_core cadre::reorg_dds PRIVATE_DEPS cadre::dds cadre::idl fmt::fmt)
