# robot_bridge: the Execution Component. For now only the test agent (needs services/reorg/dds).
add_subdirectory(test_agent)
