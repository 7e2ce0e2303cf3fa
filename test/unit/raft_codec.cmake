# raft_codec_test: the binary codec of libraft messages and configurations (services/reorg/raft).
cadre_add_test(NAME raft_codec_test SRCS raft_codec_test.cpp DEPS cadre::reorg_raft cadre::testing LABELS unit)
