cadre_add_test(NAME raft_fixture_sim_test SRCS raft_fixture_sim_test.cpp
  DEPS cadre::reorg_raft cadre::reorg_core cadre::testing LABELS unit TIMEOUT 600)
