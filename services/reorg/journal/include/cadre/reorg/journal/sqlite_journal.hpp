// SqliteJournal: the Journal on local disk (SQLite, WAL).
//
//   auto j = SqliteJournal::open("/var/lib/cadre/r1.db");   // creates the schema if new
//   j->append(entries);   // one transaction; on return it is on disk
//
// What is synced when: the database runs in WAL mode with synchronous=FULL, so every append()
// and save_snapshot() is fsynced before it returns. The service appends a batch of entries
// before it acknowledges them to their senders, so an acknowledged input survives kill -9 and
// power loss. Snapshots replace the entries they cover in the same transaction.
// Thread-safety: one owner; the connection is not shared.
#pragma once

#include <memory>
#include <string>

#include "cadre/reorg/journal.hpp"

struct sqlite3;

namespace cadre::reorg {

class SqliteJournal final : public Journal {
 public:
  [[nodiscard]] static Result<std::unique_ptr<SqliteJournal>> open(const std::string& path);
  ~SqliteJournal() override;
  SqliteJournal(const SqliteJournal&) = delete;
  SqliteJournal& operator=(const SqliteJournal&) = delete;

  Result<void> append(std::span<const LogEntry> entries) override;
  Result<void> save_snapshot(const ReplicaLog::Snapshot& s, std::uint64_t epoch) override;
  Result<void> save_epoch(std::uint64_t epoch) override;
  Result<Recovered> load() override;

 private:
  explicit SqliteJournal(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  Result<void> exec(const char* sql);
  sqlite3* db_;
  std::string path_;
};

}  // namespace cadre::reorg
