# RaftStore: the contract suite over MemoryRaftStore and SqliteRaftStore, and each one's own tests.
cadre_add_test(NAME raft_store_test SRCS raft_store_test.cpp
  DEPS cadre::reorg_journal cadre::reorg_raft cadre::testing SQLite::SQLite3 LABELS unit)
