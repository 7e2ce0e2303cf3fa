# cadre::reorg_raft: Raft (libraft) under cadre-reorgd: the message codec, the RaftStore port
# and its in-memory implementation, cadre's raft_io and the Consensus wrapper. No DDS, no SQLite.
cadre_add_library(NAME reorg_raft
  SRCS src/codec.cpp src/memory_store.cpp
  PUBLIC_DEPS cadre::common PkgConfig::RAFT)
