// Private to cadre::reorg_journal: the one seam where SQLite return codes become cadre errors, and
// the small RAII pieces (prepared statement, transaction) that sqlite_raft_store.cpp uses.
//
//   Statement insert{db, "INSERT INTO t (a) VALUES (?1)", who};
//   if (auto ok = insert.ready(); !ok) return ok;
//   Transaction tx{db, who};            // BEGIN IMMEDIATE; ROLLBACK in the destructor unless committed
//   if (auto ok = tx.begin(); !ok) return ok;
//   ... if (auto ok = check(db, sqlite3_step(insert.get()), "insert", who); !ok) return ok;
//   return tx.commit();
//
// The mapping (check()): SQLITE_OK / ROW / DONE are success; SQLITE_FULL is kIo "the disk is
// full"; SQLITE_NOTADB is kInvalidInput "not an SQLite database"; SQLITE_CONSTRAINT is kConflict;
// SQLITE_CORRUPT, SQLITE_READONLY, SQLITE_CANTOPEN, SQLITE_BUSY / LOCKED and everything else are
// kIo with SQLite's own message. `who` prefixes every message ("journal", "raft store '/x.db'").
// Thread-safety: none; one owner per connection.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "cadre/common/error.hpp"

namespace cadre::reorg::sqlite {

inline Result<void> check(sqlite3* db, int rc, std::string_view what, std::string_view who = "journal") {
  if (rc == SQLITE_OK || rc == SQLITE_DONE || rc == SQLITE_ROW) return {};
  // sqlite3_errmsg describes the connection's last error, which is this one (one owner).
  const char* msg = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  switch (rc & 0xff) {
    case SQLITE_FULL:
      return fail(ErrorCode::kIo, "{}: {}: the disk is full ({}, {})", who, what, msg, rc);
    case SQLITE_NOTADB:
      return fail(ErrorCode::kInvalidInput, "{}: {}: the file is not an SQLite database ({}, {})", who, what, msg, rc);
    case SQLITE_CORRUPT:
      return fail(ErrorCode::kIo, "{}: {}: the database file is corrupt ({}, {})", who, what, msg, rc);
    case SQLITE_READONLY:
      return fail(ErrorCode::kIo, "{}: {}: the database is read-only ({}, {})", who, what, msg, rc);
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return fail(ErrorCode::kIo, "{}: {}: the database is locked by another connection ({}, {})", who, what, msg, rc);
    case SQLITE_CONSTRAINT:
      return fail(ErrorCode::kConflict, "{}: {}: {} ({})", who, what, msg, rc);
    default:
      return fail(ErrorCode::kIo, "{}: {}: {} ({})", who, what, msg, rc);
  }
}

// RAII prepared statement.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql, std::string_view who = "journal") : db_(db), who_(who) {
    rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  [[nodiscard]] Result<void> ready() const { return check(db_, rc_, "prepare", who_); }
  sqlite3_stmt* get() { return stmt_; }

 private:
  sqlite3* db_;
  std::string_view who_;  // the owner's string, which outlives the statement
  sqlite3_stmt* stmt_ = nullptr;
  int rc_;
};

// BEGIN IMMEDIATE (the write lock is taken at once, so a busy database fails here, before any
// work). Destroyed without a successful commit(), it rolls back: an early return leaves nothing
// partial. SQLite rolls some errors (SQLITE_FULL among them) back by itself; then there is no
// transaction left to roll back, which sqlite3_get_autocommit tells.
class Transaction {
 public:
  Transaction(sqlite3* db, std::string_view who) : db_(db), who_(who) {}
  ~Transaction() {
    if (open_ && sqlite3_get_autocommit(db_) == 0) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  [[nodiscard]] Result<void> begin(const char* sql = "BEGIN IMMEDIATE") {
    if (auto ok = check(db_, sqlite3_exec(db_, sql, nullptr, nullptr, nullptr), "begin transaction", who_); !ok) return ok;
    open_ = true;
    return {};
  }
  [[nodiscard]] Result<void> commit() {
    if (auto ok = check(db_, sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr), "commit", who_); !ok) return ok;
    open_ = false;
    return {};
  }

 private:
  sqlite3* db_;
  std::string_view who_;
  bool open_ = false;
};

inline Result<void> bind_text(sqlite3* db, sqlite3_stmt* s, int i, const std::string& text, std::string_view who = "journal") {
  return check(db, sqlite3_bind_text(s, i, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT), "bind", who);
}
// A zero-length blob, not NULL, for empty bytes (std::string::data() is never null).
inline Result<void> bind_blob(sqlite3* db, sqlite3_stmt* s, int i, const std::string& bytes, std::string_view who) {
  return check(db, sqlite3_bind_blob64(s, i, bytes.data(), bytes.size(), SQLITE_TRANSIENT), "bind", who);
}
// Unsigned values are stored as their int64 bit pattern and read back the same way.
inline Result<void> bind_u64(sqlite3* db, sqlite3_stmt* s, int i, std::uint64_t v, std::string_view who = "journal") {
  return check(db, sqlite3_bind_int64(s, i, static_cast<sqlite3_int64>(v)), "bind", who);
}
inline std::uint64_t column_u64(sqlite3_stmt* s, int i) { return static_cast<std::uint64_t>(sqlite3_column_int64(s, i)); }
inline std::string column_text(sqlite3_stmt* s, int i) {
  const unsigned char* t = sqlite3_column_text(s, i);
  return t == nullptr ? std::string{} : std::string{reinterpret_cast<const char*>(t),  // NOLINT: SQLite's text is UTF-8 bytes
                                                    static_cast<std::size_t>(sqlite3_column_bytes(s, i))};
}
inline std::string column_blob(sqlite3_stmt* s, int i) {
  const void* b = sqlite3_column_blob(s, i);
  return b == nullptr ? std::string{} : std::string{static_cast<const char*>(b), static_cast<std::size_t>(sqlite3_column_bytes(s, i))};
}

}  // namespace cadre::reorg::sqlite
