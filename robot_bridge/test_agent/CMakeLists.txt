# cadre::test_agent and cadre-test-agent: a scriptable stand-in robot for system tests (header).
# Its DDS side is the bridge's own AgentLink (robot_bridge/dds) and its events go through the bridge's
# Outbox (robot_bridge/core), so every system test exercises both.
cadre_add_library(NAME test_agent SRCS src/test_agent.cpp
  PUBLIC_DEPS cadre::common PRIVATE_DEPS cadre::bridge_core cadre::bridge_dds cadre::reorg_dds fmt::fmt)
cadre_add_executable(NAME cadre-test-agent SRCS test_agent_main.cpp
  DEPS cadre::test_agent cadre::bridge_core CLI11::CLI11 fmt::fmt)
