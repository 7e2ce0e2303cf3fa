#include "cadre/reorg/journal/sqlite_journal.hpp"

#include <sqlite3.h>

#include "sqlite_util.hpp"

namespace cadre::reorg {

namespace {
// The SQLite seam (check(), Statement, binds) is shared with sqlite_raft_store.cpp.
using sqlite::bind_text;
using sqlite::bind_u64;
using sqlite::check;
using sqlite::column_text;
using sqlite::Statement;
}  // namespace

#define CADRE_JOURNAL_TRY(expr)                  \
  if (auto r_ = (expr); !r_) {                   \
    (void)exec("ROLLBACK");                      \
    return std::unexpected(r_.error());          \
  }

Result<std::unique_ptr<SqliteJournal>> SqliteJournal::open(const std::string& path) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    auto err = fail(ErrorCode::kIo, "journal: cannot open '{}': {}", path, db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
    sqlite3_close(db);
    return err;
  }
  std::unique_ptr<SqliteJournal> j{new SqliteJournal(db, path)};
  for (const char* sql : {"PRAGMA journal_mode=WAL", "PRAGMA synchronous=FULL",
                          "CREATE TABLE IF NOT EXISTS entries (idx INTEGER PRIMARY KEY, doc TEXT NOT NULL)",
                          "CREATE TABLE IF NOT EXISTS snapshot (id INTEGER PRIMARY KEY CHECK (id = 1), doc TEXT NOT NULL)",
                          "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value INTEGER NOT NULL)"}) {
    if (auto ok = j->exec(sql); !ok) return std::unexpected(ok.error());
  }
  return j;
}

SqliteJournal::~SqliteJournal() { sqlite3_close(db_); }

Result<void> SqliteJournal::exec(const char* sql) { return check(db_, sqlite3_exec(db_, sql, nullptr, nullptr, nullptr), sql); }

Result<void> SqliteJournal::append(std::span<const LogEntry> entries) {
  if (entries.empty()) return {};
  if (auto ok = exec("BEGIN IMMEDIATE"); !ok) return ok;
  Statement insert{db_, "INSERT OR REPLACE INTO entries (idx, doc) VALUES (?1, ?2)"};
  CADRE_JOURNAL_TRY(insert.ready());
  for (const auto& e : entries) {
    CADRE_JOURNAL_TRY(bind_u64(db_, insert.get(), 1, e.index));
    CADRE_JOURNAL_TRY(bind_text(db_, insert.get(), 2, encode_text(e)));
    CADRE_JOURNAL_TRY(check(db_, sqlite3_step(insert.get()), "insert entry"));
    sqlite3_reset(insert.get());
  }
  return exec("COMMIT");
}

Result<void> SqliteJournal::save_snapshot(const ReplicaLog::Snapshot& s, std::uint64_t epoch) {
  if (auto ok = exec("BEGIN IMMEDIATE"); !ok) return ok;
  {
    Statement put{db_, "INSERT OR REPLACE INTO snapshot (id, doc) VALUES (1, ?1)"};
    CADRE_JOURNAL_TRY(put.ready());
    CADRE_JOURNAL_TRY(bind_text(db_, put.get(), 1, encode(s).dump()));
    CADRE_JOURNAL_TRY(check(db_, sqlite3_step(put.get()), "write snapshot"));
    Statement trim{db_, "DELETE FROM entries WHERE idx <= ?1"};
    CADRE_JOURNAL_TRY(trim.ready());
    CADRE_JOURNAL_TRY(bind_u64(db_, trim.get(), 1, s.last_index));
    CADRE_JOURNAL_TRY(check(db_, sqlite3_step(trim.get()), "trim entries"));
    Statement meta{db_, "INSERT INTO meta (key, value) VALUES ('epoch', ?1) ON CONFLICT(key) DO UPDATE SET value = max(value, ?1)"};
    CADRE_JOURNAL_TRY(meta.ready());
    CADRE_JOURNAL_TRY(bind_u64(db_, meta.get(), 1, epoch));
    CADRE_JOURNAL_TRY(check(db_, sqlite3_step(meta.get()), "write epoch"));
  }
  return exec("COMMIT");
}

Result<void> SqliteJournal::save_epoch(std::uint64_t epoch) {
  Statement meta{db_, "INSERT INTO meta (key, value) VALUES ('epoch', ?1) ON CONFLICT(key) DO UPDATE SET value = max(value, ?1)"};
  if (auto ok = meta.ready(); !ok) return ok;
  if (auto ok = bind_u64(db_, meta.get(), 1, epoch); !ok) return ok;
  return check(db_, sqlite3_step(meta.get()), "write epoch");
}

Result<Recovered> SqliteJournal::load() {
  Recovered r;
  {
    Statement get{db_, "SELECT doc FROM snapshot WHERE id = 1"};
    if (auto ok = get.ready(); !ok) return std::unexpected(ok.error());
    if (sqlite3_step(get.get()) == SQLITE_ROW) {
      auto doc = nlohmann::json::parse(column_text(get.get(), 0), nullptr, false);
      auto s = decode_snapshot(doc);
      if (!s) return fail(ErrorCode::kInvalidInput, "journal '{}': {}", path_, s.error().message);
      r.snapshot = std::move(*s);
    }
  }
  {
    Statement all{db_, "SELECT idx, doc FROM entries ORDER BY idx"};
    if (auto ok = all.ready(); !ok) return std::unexpected(ok.error());
    while (sqlite3_step(all.get()) == SQLITE_ROW) {
      auto doc = nlohmann::json::parse(column_text(all.get(), 1), nullptr, false);
      auto e = decode_log_entry(doc);
      if (!e) return fail(ErrorCode::kInvalidInput, "journal '{}' entry {}: {}", path_, sqlite3_column_int64(all.get(), 0), e.error().message);
      r.entries.push_back(std::move(*e));
    }
  }
  {
    Statement meta{db_, "SELECT value FROM meta WHERE key = 'epoch'"};
    if (auto ok = meta.ready(); !ok) return std::unexpected(ok.error());
    if (sqlite3_step(meta.get()) == SQLITE_ROW) r.epoch = static_cast<std::uint64_t>(sqlite3_column_int64(meta.get(), 0));
  }
  return r;
}

}  // namespace cadre::reorg
