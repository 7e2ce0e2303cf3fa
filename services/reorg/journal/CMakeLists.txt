# cadre::reorg_journal: the Journal port on SQLite (the only target here that includes sqlite3.h).
cadre_add_library(NAME reorg_journal SRCS src/sqlite_journal.cpp
  PUBLIC_DEPS cadre::reorg_core PRIVATE_DEPS SQLite::SQLite3)
