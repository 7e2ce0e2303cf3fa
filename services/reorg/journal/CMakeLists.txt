# cadre::reorg_journal: the RaftStore port on SQLite (the only target here that includes
# sqlite3.h; src/sqlite_util.hpp is the one SQLite error seam).
cadre_add_library(NAME reorg_journal SRCS src/sqlite_raft_store.cpp
  PUBLIC_DEPS cadre::reorg_core cadre::reorg_raft PRIVATE_DEPS SQLite::SQLite3)
