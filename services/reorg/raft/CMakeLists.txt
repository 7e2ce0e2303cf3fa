# cadre::reorg_raft: Raft (libraft) under cadre-reorgd: the message codec, the RaftStore port
# and its in-memory implementation, cadre's raft_io, the Consensus wrapper and the service's
# state machine (ServiceFsm over the core's ReplicatedState). No DDS, no SQLite.
cadre_add_library(NAME reorg_raft
  SRCS src/codec.cpp src/memory_store.cpp src/io.cpp src/consensus.cpp src/service_fsm.cpp src/replica.cpp
  PUBLIC_DEPS cadre::common cadre::reorg_core PkgConfig::RAFT)
