// SqliteRaftStore: the RaftStore (cadre/reorg/raft/store.hpp) on local disk, one SQLite file per
// Raft server, plus an archive of finished goals' documents kept beside it.
//
//   auto s = SqliteRaftStore::open("/var/lib/cadre/r1.db");   // creates the schema if new
//   if (!s) { log(s.error().message); return 2; }
//   auto ok = (*s)->append(next_index, entries);                 // on disk when it returns
//
// Durability: WAL mode with synchronous=FULL, and every mutating call is one transaction
// (BEGIN IMMEDIATE ... COMMIT; ROLLBACK on any error, so a failed call leaves nothing partial).
// When a call returns without error its data survives kill -9 and power loss.
// Schema (version 1, recorded in `cadre_schema` as ('raft', 1)): raft_meta (one row: term,
// vote), raft_entries (idx INTEGER PRIMARY KEY, term, type, data BLOB; written with plain
// INSERT, so an entry is never overwritten in place), raft_snapshot (one row: idx, term,
// configuration BLOB, configuration_index, data BLOB), goal_archive (goal_id INTEGER PRIMARY
// KEY, doc TEXT). Unsigned 64-bit values are stored as their int64 bit pattern.
// Errors: open() refuses, with a message naming the path, a path that cannot be opened (a
// missing or unwritable directory is said so), a read-only file, a file that is not an SQLite
// database, the journal of cadre's old replication protocol (table `entries`, no
// `cadre_schema`: move it away), any other database that is not a cadre raft store, and a
// schema version this build does not know. load() / get_snapshot() check every row (column
// types, type fits in a byte) and that the entries are consecutive and follow the snapshot
// (or start at 1 without one); a bad row is kInvalidInput naming its index. SQLITE_FULL is kIo
// "the disk is full"; the store stays usable once space is back.
// Thread-safety: one owner; the connection is not shared. One process per file: nothing locks
// a second one out (SQLite would serialize their transactions, but two Raft servers would then
// share one term, vote and log).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cadre/reorg/raft/store.hpp"

struct sqlite3;

namespace cadre::reorg::raft {

class SqliteRaftStore final : public RaftStore {
 public:
  inline static constexpr int kSchemaVersion = 1;

  [[nodiscard]] static Result<std::unique_ptr<SqliteRaftStore>> open(const std::string& path);
  ~SqliteRaftStore() override;
  SqliteRaftStore(const SqliteRaftStore&) = delete;
  SqliteRaftStore& operator=(const SqliteRaftStore&) = delete;

  Result<LoadedState> load() override;
  Result<void> bootstrap(const std::string& configuration) override;
  Result<void> recover(const std::string& configuration) override;
  Result<void> set_term(std::uint64_t term) override;
  Result<void> set_vote(std::uint64_t server_id) override;
  Result<void> append(std::uint64_t first_index, std::span<const StoredEntry> entries) override;
  Result<void> truncate(std::uint64_t index) override;
  Result<void> put_snapshot(const StoredSnapshot& s, std::uint64_t trailing) override;
  Result<std::optional<StoredSnapshot>> get_snapshot() override;
  // 0 when the count cannot be read (the error shows on the next call that returns a Result).
  std::uint64_t entry_count() override;

  // The goal archive (not part of the port): documents of goals the service no longer keeps in
  // its state, by goal id. One transaction for the whole batch. Archiving a goal again with the
  // same document is a no-op; with a different one it is kConflict (nothing written). With a
  // retention set, the same transaction then deletes the oldest documents (lowest goal ids) past it.
  [[nodiscard]] Result<void> archive_goals(const std::vector<std::pair<std::uint64_t, std::string>>& docs);
  // Keeps about the newest `keep` archived goals (0: all of them, unbounded). The table may
  // exceed `keep` by a slack of max(keep / 16, 64) rows between trims, so that a trim is one
  // DELETE per slack's worth of goals, not one per batch.
  void set_archive_retention(std::uint64_t keep) { archive_keep_ = keep; }
  [[nodiscard]] std::uint64_t archive_retention() const { return archive_keep_; }
  // Up to `limit` documents of goals with id > after_id, in id order (pages: pass the last id seen).
  [[nodiscard]] Result<std::vector<std::string>> archived_goals(std::uint64_t after_id, std::size_t limit);

  // Caps the database file at about `max_bytes` (SQLite's max_page_count; 0 lifts the cap) for
  // this connection: beyond it a write fails as on a full disk. For quotas and for tests of the
  // disk-full path.
  [[nodiscard]] Result<void> set_size_limit(std::uint64_t max_bytes);

  [[nodiscard]] const std::string& path() const { return path_; }

  // A new journal (auto_vacuum=INCREMENTAL) gives up to this many free pages back to the file
  // system after each snapshot and archive trim; the WAL file is cut back to kWalSizeLimitBytes
  // after a checkpoint. So the file follows the live data instead of its largest size.
  static constexpr int kReclaimPages = 512;
  static constexpr std::int64_t kWalSizeLimitBytes = 4 << 20;

 private:
  Result<void> trim_archive(std::uint64_t inserted);
  void reclaim_free_pages();
  SqliteRaftStore(sqlite3* db, std::string path);
  Result<void> prepare_schema();
  Result<void> exec(const char* sql);
  sqlite3* db_;
  std::string path_;
  std::uint64_t archive_keep_ = 0;
  std::optional<std::uint64_t> archive_rows_;  // counted once, then kept up to date; unknown after a failure
  bool trimmed_archive_ = false;               // the last archive_goals trimmed: reclaim after its commit
  std::string who_;  // "raft store '<path>'", the prefix of every message
};

}  // namespace cadre::reorg::raft
