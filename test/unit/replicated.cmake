# ReplicatedState (services/reorg/core replicated.hpp): exactly-once intake, sender expiry,
# snapshots, the command codec and the bounded live state (GoalTree::forget). Included by
# test/unit/CMakeLists.txt.
cadre_add_test(NAME replicated_test SRCS replicated_test.cpp
  DEPS cadre::reorg_core cadre::reorg_config cadre::testing LABELS unit)
