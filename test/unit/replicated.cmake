# ReplicatedState (services/reorg/core replicated.hpp): exactly-once intake, sender expiry,
# snapshots, the command codec and the bounded live state (GoalTree::forget). Included by
# test/unit/CMakeLists.txt.
cadre_add_test(NAME replicated_test SRCS replicated_test.cpp
  DEPS cadre::reorg_core cadre::reorg_config cadre::testing LABELS unit)
# The command codec (command_codec.hpp): the binary format's round trip, the JSON format's
# accepted set, malformed bytes, old journals' JSON commands (test/unit/golden/command_json_v0.json).
cadre_add_test(NAME command_codec_test SRCS command_codec_test.cpp
  DEPS cadre::reorg_core cadre::reorg_config cadre::testing LABELS unit)
