# The senders' DDS sides against a stand-in service in the test process (real DDS on loopback):
# AgentLink (cadre-bridge, cadre-test-agent) and ConsoleNode (cadre-console): incarnations, acks
# of their source and incarnation only, the highest term, refusals (min_incarnation).
cadre_add_test(NAME bridge_link_component_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/bridge_link_test.cpp
  DEPS cadre::bridge_dds cadre::reorg_dds cadre::dds cadre::idl cadre::testing
  LABELS component
  TIMEOUT 60)
if(TARGET cadre::console_dds)
  cadre_add_test(NAME console_node_component_test
    SRCS ${CMAKE_CURRENT_LIST_DIR}/console_node_test.cpp
    DEPS cadre::console_dds cadre::reorg_dds cadre::dds cadre::idl cadre::testing
    LABELS component
    TIMEOUT 60)
endif()
# cadre-test-agent's announced pose (TestAgent on real DDS).
cadre_add_test(NAME test_agent_component_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/test_agent_pose_test.cpp
  DEPS cadre::test_agent cadre::reorg_dds cadre::dds cadre::idl cadre::testing
  LABELS component
  TIMEOUT 60)
