#include "cadre/reorg/journal/sqlite_raft_store.hpp"

#include <fcntl.h>
#include <raft.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <limits>
#include <set>

#include "sqlite_util.hpp"

namespace cadre::reorg::raft {

namespace {
using sqlite::bind_blob;
using sqlite::bind_text;
using sqlite::bind_u64;
using sqlite::check;
using sqlite::column_blob;
using sqlite::column_text;
using sqlite::column_u64;
using sqlite::Statement;
using sqlite::Transaction;

constexpr const char* kSchema[] = {
    "CREATE TABLE cadre_schema (name TEXT PRIMARY KEY, version INTEGER NOT NULL)",
    "CREATE TABLE raft_meta (id INTEGER PRIMARY KEY CHECK (id = 1), term INTEGER NOT NULL, vote INTEGER NOT NULL)",
    "CREATE TABLE raft_entries (idx INTEGER PRIMARY KEY, term INTEGER NOT NULL, type INTEGER NOT NULL, data BLOB NOT NULL)",
    "CREATE TABLE raft_snapshot (id INTEGER PRIMARY KEY CHECK (id = 1), idx INTEGER NOT NULL, term INTEGER NOT NULL,"
    " configuration BLOB NOT NULL, configuration_index INTEGER NOT NULL, data BLOB NOT NULL)",
    "CREATE TABLE goal_archive (goal_id INTEGER PRIMARY KEY, doc TEXT NOT NULL)",
};
constexpr const char* kTables[] = {"cadre_schema", "raft_meta", "raft_entries", "raft_snapshot", "goal_archive"};

// sqlite3_step as a Result: true on a row, false when done.
Result<bool> next_row(sqlite3* db, Statement& s, std::string_view what, std::string_view who) {
  const int rc = sqlite3_step(s.get());
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  if (auto ok = check(db, rc, what, who); !ok) return std::unexpected(ok.error());
  return false;
}

// Column readers that check what a corrupt or foreign row could hold instead.
Result<std::uint64_t> integer_column(sqlite3_stmt* s, int i, std::string_view who, std::string_view row, const char* name) {
  if (sqlite3_column_type(s, i) != SQLITE_INTEGER) {
    return fail(ErrorCode::kInvalidInput, "{}: {}: column '{}' is not an integer", who, row, name);
  }
  return column_u64(s, i);
}
Result<std::string> blob_column(sqlite3_stmt* s, int i, std::string_view who, std::string_view row, const char* name) {
  if (sqlite3_column_type(s, i) != SQLITE_BLOB) {
    return fail(ErrorCode::kInvalidInput, "{}: {}: column '{}' is not a blob", who, row, name);
  }
  return column_blob(s, i);
}

// Where the log ends, read inside the caller's transaction.
struct Tail {
  bool any_entries = false;
  std::uint64_t last_index = 0;  // of the last entry, 0 without one
  std::uint64_t last_term = 0;
  std::optional<std::uint64_t> snapshot_index;
  std::uint64_t snapshot_term = 0;
  // The index the next append must use.
  [[nodiscard]] std::uint64_t next_index() const {
    if (any_entries) return last_index + 1;
    return snapshot_index ? *snapshot_index + 1 : 1;
  }
};

Result<Tail> read_tail(sqlite3* db, std::string_view who) {
  Tail t;
  {
    // The primary key's last row: no scan (this runs on every append).
    Statement last{db, "SELECT idx, term FROM raft_entries ORDER BY idx DESC LIMIT 1", who};
    if (auto ok = last.ready(); !ok) return std::unexpected(ok.error());
    auto row = next_row(db, last, "read the last entry", who);
    if (!row) return std::unexpected(row.error());
    if (*row) {
      t.last_index = column_u64(last.get(), 0);
      t.last_term = column_u64(last.get(), 1);
      t.any_entries = true;
    }
  }
  Statement snap{db, "SELECT idx, term FROM raft_snapshot WHERE id = 1", who};
  if (auto ok = snap.ready(); !ok) return std::unexpected(ok.error());
  auto row = next_row(db, snap, "read the snapshot", who);
  if (!row) return std::unexpected(row.error());
  if (*row) {
    t.snapshot_index = column_u64(snap.get(), 0);
    t.snapshot_term = column_u64(snap.get(), 1);
  }
  return t;
}

Result<void> insert_entry(sqlite3* db, Statement& insert, std::uint64_t index, const StoredEntry& e, std::string_view who) {
  if (auto ok = bind_u64(db, insert.get(), 1, index, who); !ok) return ok;
  if (auto ok = bind_u64(db, insert.get(), 2, e.term, who); !ok) return ok;
  if (auto ok = bind_u64(db, insert.get(), 3, e.type, who); !ok) return ok;
  if (auto ok = bind_blob(db, insert.get(), 4, e.data, who); !ok) return ok;
  auto ok = check(db, sqlite3_step(insert.get()), fmt::format("insert entry {}", index), who);
  sqlite3_reset(insert.get());
  return ok;
}

constexpr const char* kInsertEntry = "INSERT INTO raft_entries (idx, term, type, data) VALUES (?1, ?2, ?3, ?4)";

Result<void> write_meta(sqlite3* db, std::uint64_t term, std::uint64_t vote, std::string_view who) {
  Statement put{db, "UPDATE raft_meta SET term = ?1, vote = ?2 WHERE id = 1", who};
  if (auto ok = put.ready(); !ok) return ok;
  if (auto ok = bind_u64(db, put.get(), 1, term, who); !ok) return ok;
  if (auto ok = bind_u64(db, put.get(), 2, vote, who); !ok) return ok;
  if (auto ok = check(db, sqlite3_step(put.get()), "write term and vote", who); !ok) return ok;
  if (sqlite3_changes(db) != 1) return fail(ErrorCode::kInvalidInput, "{}: the raft_meta row is missing", who);
  return {};
}

Result<std::optional<StoredSnapshot>> read_snapshot(sqlite3* db, std::string_view who) {
  Statement get{db, "SELECT idx, term, configuration, configuration_index, data FROM raft_snapshot WHERE id = 1", who};
  if (auto ok = get.ready(); !ok) return std::unexpected(ok.error());
  auto row = next_row(db, get, "read the snapshot", who);
  if (!row) return std::unexpected(row.error());
  if (!*row) return std::optional<StoredSnapshot>{};
  StoredSnapshot s;
  auto index = integer_column(get.get(), 0, who, "snapshot", "idx");
  if (!index) return std::unexpected(index.error());
  s.index = *index;
  const std::string row_name = fmt::format("snapshot at index {}", s.index);
  auto term = integer_column(get.get(), 1, who, row_name, "term");
  if (!term) return std::unexpected(term.error());
  auto conf = blob_column(get.get(), 2, who, row_name, "configuration");
  if (!conf) return std::unexpected(conf.error());
  auto conf_index = integer_column(get.get(), 3, who, row_name, "configuration_index");
  if (!conf_index) return std::unexpected(conf_index.error());
  auto data = blob_column(get.get(), 4, who, row_name, "data");
  if (!data) return std::unexpected(data.error());
  s.term = *term;
  s.configuration = std::move(*conf);
  s.configuration_index = *conf_index;
  s.data = std::move(*data);
  return std::optional<StoredSnapshot>{std::move(s)};
}

// Why a file could not be opened, as far as the directory tells (effective ids: AT_EACCESS).
std::string directory_hint(const std::string& path) {
  std::filesystem::path dir = std::filesystem::path{path}.parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return fmt::format("; the directory '{}' does not exist", dir.string());
  if (::faccessat(AT_FDCWD, dir.c_str(), W_OK | X_OK, AT_EACCESS) != 0) {
    return fmt::format("; the directory '{}' is not writable (SQLite needs to create '-wal' and '-shm' files there)", dir.string());
  }
  return {};
}
}  // namespace

SqliteRaftStore::SqliteRaftStore(sqlite3* db, std::string path)
    : db_(db), path_(std::move(path)), who_(fmt::format("raft store '{}'", path_)) {}

SqliteRaftStore::~SqliteRaftStore() { sqlite3_close(db_); }

Result<void> SqliteRaftStore::exec(const char* sql) { return check(db_, sqlite3_exec(db_, sql, nullptr, nullptr, nullptr), sql, who_); }

Result<std::unique_ptr<SqliteRaftStore>> SqliteRaftStore::open(const std::string& path) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    auto err = fail(ErrorCode::kIo, "raft store '{}': cannot open: {}{}", path, db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc),
                    directory_hint(path));
    sqlite3_close(db);
    return err;
  }
  sqlite3_extended_result_codes(db, 1);
  std::unique_ptr<SqliteRaftStore> s{new SqliteRaftStore(db, path)};
  if (sqlite3_db_readonly(db, "main") == 1) {
    return fail(ErrorCode::kIo, "raft store '{}': the file is read-only (a store must be writable)", path);
  }
  if (auto ok = s->prepare_schema(); !ok) {
    Error e = ok.error();
    if (e.code == ErrorCode::kIo) e.message += directory_hint(path);
    return std::unexpected(std::move(e));
  }
  return s;
}

Result<void> SqliteRaftStore::prepare_schema() {
  std::set<std::string> tables;
  {
    Statement list{db_, "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'", who_};
    if (auto ok = list.ready(); !ok) {
      if (ok.error().code == ErrorCode::kInvalidInput) {  // SQLITE_NOTADB
        return fail(ErrorCode::kInvalidInput, "{}: the file is not a cadre journal (not an SQLite database)", who_);
      }
      return ok;
    }
    for (;;) {
      auto row = next_row(db_, list, "list tables", who_);
      if (!row) return std::unexpected(row.error());
      if (!*row) break;
      tables.insert(column_text(list.get(), 0));
    }
  }
  const bool is_new = tables.empty();
  if (tables.contains("cadre_schema")) {
    Statement version{db_, "SELECT version FROM cadre_schema WHERE name = 'raft'", who_};
    if (auto ok = version.ready(); !ok) return ok;
    auto row = next_row(db_, version, "read the schema version", who_);
    if (!row) return std::unexpected(row.error());
    if (!*row) return fail(ErrorCode::kInvalidInput, "{}: a cadre database, but not a raft store (no 'raft' row in cadre_schema)", who_);
    if (sqlite3_column_type(version.get(), 0) != SQLITE_INTEGER || sqlite3_column_int64(version.get(), 0) != kSchemaVersion) {
      return fail(ErrorCode::kInvalidInput, "{}: raft schema version '{}', this build reads version {}", who_, column_text(version.get(), 0),
                  kSchemaVersion);
    }
    for (const char* t : kTables) {
      if (!tables.contains(t)) return fail(ErrorCode::kInvalidInput, "{}: the table '{}' is missing (a damaged store)", who_, t);
    }
  } else if (tables.contains("entries")) {
    return fail(ErrorCode::kInvalidInput,
                "{}: this is a journal of cadre's old replication protocol (table 'entries', no 'cadre_schema'), which the Raft "
                "store cannot read; move it away and start the replica on a new store",
                who_);
  } else if (!is_new) {
    std::string names;
    for (const auto& t : tables) names += (names.empty() ? "" : ", ") + t;
    return fail(ErrorCode::kInvalidInput, "{}: the file is not a cadre journal (it has the tables {})", who_, names);
  }

  // A new journal gives the pages it frees back to the file system (reclaim_free_pages below):
  // the raft log peaks while snapshots lag behind a burst and the archive is trimmed, and without
  // this the file would keep its largest size for ever. It must be set before the first table;
  // a journal created without it keeps its free pages for reuse (VACUUM converts it offline).
  if (is_new) {
    if (auto ok = exec("PRAGMA auto_vacuum=INCREMENTAL"); !ok) return ok;
  }
  {
    // journal_mode answers with the mode it is in: anything but "wal" means it could not switch.
    Statement wal{db_, "PRAGMA journal_mode=WAL", who_};
    if (auto ok = wal.ready(); !ok) return ok;
    auto row = next_row(db_, wal, "PRAGMA journal_mode=WAL", who_);
    if (!row) return std::unexpected(row.error());
    const std::string mode = *row ? column_text(wal.get(), 0) : std::string{};
    if (mode != "wal") return fail(ErrorCode::kIo, "{}: cannot switch to WAL mode (the journal mode is '{}')", who_, mode);
  }
  if (auto ok = exec("PRAGMA synchronous=FULL"); !ok) return ok;
  // After a checkpoint has copied the WAL back, the next write truncates the WAL file to this
  // size instead of keeping the largest it reached under a burst.
  if (auto ok = exec(fmt::format("PRAGMA journal_size_limit = {}", kWalSizeLimitBytes).c_str()); !ok) return ok;
  if (!is_new) return {};

  Transaction tx{db_, who_};
  if (auto ok = tx.begin(); !ok) return ok;
  for (const char* sql : kSchema) {
    if (auto ok = exec(sql); !ok) return ok;
  }
  if (auto ok = exec(fmt::format("INSERT INTO cadre_schema (name, version) VALUES ('raft', {})", kSchemaVersion).c_str()); !ok) return ok;
  if (auto ok = exec("INSERT INTO raft_meta (id, term, vote) VALUES (1, 0, 0)"); !ok) return ok;
  return tx.commit();
}

Result<LoadedState> SqliteRaftStore::load() {
  LoadedState st;
  // A read transaction: every table as of one moment.
  Transaction tx{db_, who_};
  if (auto ok = tx.begin("BEGIN"); !ok) return std::unexpected(ok.error());
  {
    Statement meta{db_, "SELECT term, vote FROM raft_meta WHERE id = 1", who_};
    if (auto ok = meta.ready(); !ok) return std::unexpected(ok.error());
    auto row = next_row(db_, meta, "read term and vote", who_);
    if (!row) return std::unexpected(row.error());
    if (!*row) return fail(ErrorCode::kInvalidInput, "{}: the raft_meta row is missing", who_);
    auto term = integer_column(meta.get(), 0, who_, "raft_meta", "term");
    if (!term) return std::unexpected(term.error());
    auto vote = integer_column(meta.get(), 1, who_, "raft_meta", "vote");
    if (!vote) return std::unexpected(vote.error());
    st.term = *term;
    st.voted_for = *vote;
  }
  auto snapshot = read_snapshot(db_, who_);
  if (!snapshot) return std::unexpected(snapshot.error());
  st.snapshot = std::move(*snapshot);
  st.start_index = st.snapshot ? st.snapshot->index + 1 : 1;

  Statement all{db_, "SELECT idx, term, type, data FROM raft_entries ORDER BY idx", who_};
  if (auto ok = all.ready(); !ok) return std::unexpected(ok.error());
  std::uint64_t expected = 0;  // the index the next row must have
  for (;;) {
    auto row = next_row(db_, all, "read entries", who_);
    if (!row) return std::unexpected(row.error());
    if (!*row) break;
    // idx is the rowid alias: always an integer.
    const std::uint64_t index = column_u64(all.get(), 0);
    const std::string row_name = fmt::format("entry {}", index);
    if (st.entries.empty()) {
      // The first entry follows the snapshot (or a kept trailing part of it), or is entry 1.
      const std::uint64_t latest_first = st.snapshot ? st.snapshot->index + 1 : 1;
      if (index == 0 || index > latest_first) {
        return fail(ErrorCode::kInvalidInput, "{}: the log starts at entry {}, but entry {} is missing (gap after {})", who_, index,
                    latest_first, st.snapshot ? fmt::format("the snapshot at {}", st.snapshot->index) : std::string{"the start"});
      }
      st.start_index = index;
    } else if (index != expected) {
      return fail(ErrorCode::kInvalidInput, "{}: entry {} is missing (the log jumps from {} to {})", who_, expected, expected - 1, index);
    }
    expected = index + 1;
    auto term = integer_column(all.get(), 1, who_, row_name, "term");
    if (!term) return std::unexpected(term.error());
    auto type = integer_column(all.get(), 2, who_, row_name, "type");
    if (!type) return std::unexpected(type.error());
    if (*type > std::numeric_limits<std::uint8_t>::max()) {
      return fail(ErrorCode::kInvalidInput, "{}: {}: type {} does not fit in a byte", who_, row_name, static_cast<std::int64_t>(*type));
    }
    auto data = blob_column(all.get(), 3, who_, row_name, "data");
    if (!data) return std::unexpected(data.error());
    st.entries.push_back(StoredEntry{*term, static_cast<std::uint8_t>(*type), std::move(*data)});
  }
  if (auto ok = tx.commit(); !ok) return std::unexpected(ok.error());
  return st;
}

Result<void> SqliteRaftStore::bootstrap(const std::string& configuration) {
  Transaction tx{db_, who_};
  if (auto ok = tx.begin(); !ok) return ok;
  auto tail = read_tail(db_, who_);
  if (!tail) return std::unexpected(tail.error());
  Statement meta{db_, "SELECT term, vote FROM raft_meta WHERE id = 1", who_};
  if (auto ok = meta.ready(); !ok) return ok;
  auto row = next_row(db_, meta, "read term and vote", who_);
  if (!row) return std::unexpected(row.error());
  if (!*row) return fail(ErrorCode::kInvalidInput, "{}: the raft_meta row is missing", who_);
  const std::uint64_t term = column_u64(meta.get(), 0);
  const std::uint64_t vote = column_u64(meta.get(), 1);
  if (term != 0 || vote != 0 || tail->any_entries || tail->snapshot_index) {
    return fail(ErrorCode::kConflict, "{}: bootstrap: the store is not new (term {}, {} entries{})", who_, term,
                entry_count(), tail->snapshot_index ? ", a snapshot" : "");
  }
  if (auto ok = write_meta(db_, 1, 0, who_); !ok) return ok;
  Statement insert{db_, kInsertEntry, who_};
  if (auto ok = insert.ready(); !ok) return ok;
  if (auto ok = insert_entry(db_, insert, 1, StoredEntry{1, RAFT_CHANGE, configuration}, who_); !ok) return ok;
  return tx.commit();
}

Result<void> SqliteRaftStore::recover(const std::string& configuration) {
  Transaction tx{db_, who_};
  if (auto ok = tx.begin(); !ok) return ok;
  auto tail = read_tail(db_, who_);
  if (!tail) return std::unexpected(tail.error());
  if (!tail->any_entries && !tail->snapshot_index) {
    return fail(ErrorCode::kConflict, "{}: recover: the store has no entry and no snapshot (bootstrap it)", who_);
  }
  const std::uint64_t term = tail->any_entries ? tail->last_term : tail->snapshot_term;
  Statement insert{db_, kInsertEntry, who_};
  if (auto ok = insert.ready(); !ok) return ok;
  if (auto ok = insert_entry(db_, insert, tail->next_index(), StoredEntry{term, RAFT_CHANGE, configuration}, who_); !ok) return ok;
  return tx.commit();
}

Result<void> SqliteRaftStore::set_term(std::uint64_t term) {
  Transaction tx{db_, who_};
  if (auto ok = tx.begin(); !ok) return ok;
  if (auto ok = write_meta(db_, term, 0, who_); !ok) return ok;
  return tx.commit();
}

Result<void> SqliteRaftStore::set_vote(std::uint64_t server_id) {
  Transaction tx{db_, who_};
  if (auto ok = tx.begin(); !ok) return ok;
  Statement put{db_, "UPDATE raft_meta SET vote = ?1 WHERE id = 1", who_};
  if (auto ok = put.ready(); !ok) return ok;
  if (auto ok = bind_u64(db_, put.get(), 1, server_id, who_); !ok) return ok;
  if (auto ok = check(db_, sqlite3_step(put.get()), "write vote", who_); !ok) return ok;
  if (sqlite3_changes(db_) != 1) return fail(ErrorCode::kInvalidInput, "{}: the raft_meta row is missing", who_);
  return tx.commit();
}

Result<void> SqliteRaftStore::append(std::uint64_t first_index, std::span<const StoredEntry> entries) {
  Transaction tx{db_, who_};
  if (auto ok = tx.begin(); !ok) return ok;
  auto tail = read_tail(db_, who_);
  if (!tail) return std::unexpected(tail.error());
  if (first_index != tail->next_index()) {
    return fail(ErrorCode::kConflict, "{}: append at index {}: the next index is {}", who_, first_index, tail->next_index());
  }
  Statement insert{db_, kInsertEntry, who_};
  if (auto ok = insert.ready(); !ok) return ok;
  std::uint64_t index = first_index;
  for (const auto& e : entries) {
    if (auto ok = insert_entry(db_, insert, index++, e, who_); !ok) return ok;
  }
  return tx.commit();
}

Result<void> SqliteRaftStore::truncate(std::uint64_t index) {
  if (index == 0) return fail(ErrorCode::kInvalidInput, "{}: truncate at index 0 (entries start at 1)", who_);
  Transaction tx{db_, who_};
  if (auto ok = tx.begin(); !ok) return ok;
  Statement del{db_, "DELETE FROM raft_entries WHERE idx >= ?1", who_};
  if (auto ok = del.ready(); !ok) return ok;
  if (auto ok = bind_u64(db_, del.get(), 1, index, who_); !ok) return ok;
  if (auto ok = check(db_, sqlite3_step(del.get()), "truncate entries", who_); !ok) return ok;
  return tx.commit();
}

Result<void> SqliteRaftStore::put_snapshot(const StoredSnapshot& s, std::uint64_t trailing) {
  Transaction tx{db_, who_};
  if (auto ok = tx.begin(); !ok) return ok;
  Statement put{db_,
                "INSERT INTO raft_snapshot (id, idx, term, configuration, configuration_index, data) VALUES (1, ?1, ?2, ?3, ?4, ?5)"
                " ON CONFLICT(id) DO UPDATE SET idx = excluded.idx, term = excluded.term, configuration = excluded.configuration,"
                " configuration_index = excluded.configuration_index, data = excluded.data",
                who_};
  if (auto ok = put.ready(); !ok) return ok;
  if (auto ok = bind_u64(db_, put.get(), 1, s.index, who_); !ok) return ok;
  if (auto ok = bind_u64(db_, put.get(), 2, s.term, who_); !ok) return ok;
  if (auto ok = bind_blob(db_, put.get(), 3, s.configuration, who_); !ok) return ok;
  if (auto ok = bind_u64(db_, put.get(), 4, s.configuration_index, who_); !ok) return ok;
  if (auto ok = bind_blob(db_, put.get(), 5, s.data, who_); !ok) return ok;
  if (auto ok = check(db_, sqlite3_step(put.get()), "write snapshot", who_); !ok) return ok;
  if (trailing == 0) {
    if (auto ok = exec("DELETE FROM raft_entries"); !ok) return ok;
  } else if (s.index > trailing) {
    Statement del{db_, "DELETE FROM raft_entries WHERE idx <= ?1", who_};
    if (auto ok = del.ready(); !ok) return ok;
    if (auto ok = bind_u64(db_, del.get(), 1, s.index - trailing, who_); !ok) return ok;
    if (auto ok = check(db_, sqlite3_step(del.get()), "delete entries the snapshot covers", who_); !ok) return ok;
  }
  if (auto ok = tx.commit(); !ok) return ok;
  reclaim_free_pages();
  return {};
}

void SqliteRaftStore::reclaim_free_pages() {
  // Best effort and bounded (kReclaimPages per call, after each snapshot and archive trim): the
  // snapshot or trim is already durable, and a journal that keeps free pages is only larger.
  // A no-op on a journal without auto_vacuum=INCREMENTAL.
  static_cast<void>(exec(fmt::format("PRAGMA incremental_vacuum({})", kReclaimPages).c_str()));
}

Result<std::optional<StoredSnapshot>> SqliteRaftStore::get_snapshot() { return read_snapshot(db_, who_); }

std::uint64_t SqliteRaftStore::entry_count() {
  Statement count{db_, "SELECT count(*) FROM raft_entries", who_};
  if (!count.ready() || sqlite3_step(count.get()) != SQLITE_ROW) return 0;
  return column_u64(count.get(), 0);
}

Result<void> SqliteRaftStore::archive_goals(const std::vector<std::pair<std::uint64_t, std::string>>& docs) {
  if (docs.empty()) return {};
  Transaction tx{db_, who_};
  if (auto ok = tx.begin(); !ok) return ok;
  Statement insert{db_, "INSERT INTO goal_archive (goal_id, doc) VALUES (?1, ?2) ON CONFLICT(goal_id) DO NOTHING", who_};
  if (auto ok = insert.ready(); !ok) return ok;
  Statement existing{db_, "SELECT doc FROM goal_archive WHERE goal_id = ?1", who_};
  if (auto ok = existing.ready(); !ok) return ok;
  std::uint64_t inserted = 0;
  for (const auto& [id, doc] : docs) {
    if (auto ok = bind_u64(db_, insert.get(), 1, id, who_); !ok) return ok;
    if (auto ok = bind_text(db_, insert.get(), 2, doc, who_); !ok) return ok;
    if (auto ok = check(db_, sqlite3_step(insert.get()), fmt::format("archive goal {}", id), who_); !ok) return ok;
    sqlite3_reset(insert.get());
    if (sqlite3_changes(db_) == 1) {
      ++inserted;
      continue;
    }
    // Already archived (or twice in this batch): the same document is fine, another is a conflict.
    if (auto ok = bind_u64(db_, existing.get(), 1, id, who_); !ok) return ok;
    auto row = next_row(db_, existing, "read an archived goal", who_);
    if (!row) return std::unexpected(row.error());
    const bool same = *row && column_text(existing.get(), 0) == doc;
    sqlite3_reset(existing.get());
    if (!same) return fail(ErrorCode::kConflict, "{}: goal {} is already archived with another document", who_, id);
  }
  if (archive_keep_ > 0) {
    auto trimmed = trim_archive(inserted);
    if (!trimmed) {
      archive_rows_.reset();
      return trimmed;
    }
  }
  auto ok = tx.commit();
  if (!ok) {
    archive_rows_.reset();
    return ok;
  }
  if (trimmed_archive_) {
    trimmed_archive_ = false;
    reclaim_free_pages();
  }
  return ok;
}

// Inside archive_goals' transaction: the oldest rows past the retention go.
Result<void> SqliteRaftStore::trim_archive(std::uint64_t inserted) {
  if (!archive_rows_) {
    Statement count{db_, "SELECT count(*) FROM goal_archive", who_};
    if (auto ok = count.ready(); !ok) return ok;
    auto row = next_row(db_, count, "count archived goals", who_);
    if (!row) return std::unexpected(row.error());
    archive_rows_ = *row ? column_u64(count.get(), 0) : 0;
  } else {
    *archive_rows_ += inserted;
  }
  const std::uint64_t slack = std::max<std::uint64_t>(archive_keep_ / 16, 64);
  if (*archive_rows_ <= archive_keep_ + slack) return {};
  const std::uint64_t excess = *archive_rows_ - archive_keep_;
  Statement trim{db_,
                 "DELETE FROM goal_archive WHERE goal_id < (SELECT goal_id FROM goal_archive ORDER BY goal_id LIMIT 1 "
                 "OFFSET ?1)",
                 who_};
  if (auto ok = trim.ready(); !ok) return ok;
  if (auto ok = bind_u64(db_, trim.get(), 1, excess, who_); !ok) return ok;
  if (auto ok = check(db_, sqlite3_step(trim.get()), "trim the goal archive", who_); !ok) return ok;
  *archive_rows_ -= static_cast<std::uint64_t>(sqlite3_changes(db_));
  trimmed_archive_ = true;
  return {};
}

Result<std::vector<std::string>> SqliteRaftStore::archived_goals(std::uint64_t after_id, std::size_t limit) {
  std::vector<std::string> docs;
  if (limit == 0) return docs;
  Statement page{db_, "SELECT goal_id, doc FROM goal_archive WHERE goal_id > ?1 ORDER BY goal_id LIMIT ?2", who_};
  if (auto ok = page.ready(); !ok) return std::unexpected(ok.error());
  if (auto ok = bind_u64(db_, page.get(), 1, after_id, who_); !ok) return std::unexpected(ok.error());
  const auto capped = std::min<std::uint64_t>(limit, static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
  if (auto ok = bind_u64(db_, page.get(), 2, capped, who_); !ok) return std::unexpected(ok.error());
  for (;;) {
    auto row = next_row(db_, page, "read archived goals", who_);
    if (!row) return std::unexpected(row.error());
    if (!*row) break;
    if (sqlite3_column_type(page.get(), 1) != SQLITE_TEXT) {
      return fail(ErrorCode::kInvalidInput, "{}: archived goal {}: column 'doc' is not text", who_, column_u64(page.get(), 0));
    }
    docs.push_back(column_text(page.get(), 1));
  }
  return docs;
}

Result<void> SqliteRaftStore::set_size_limit(std::uint64_t max_bytes) {
  const sqlite3_int64 page_size = [&] {
    Statement ps{db_, "PRAGMA page_size", who_};
    return ps.ready() && sqlite3_step(ps.get()) == SQLITE_ROW ? sqlite3_column_int64(ps.get(), 0) : 4096;
  }();
  // 0 lifts the cap: SQLite's default maximum page count.
  const std::uint64_t pages = max_bytes == 0 ? 4294967294ULL : std::max<std::uint64_t>(1, max_bytes / static_cast<std::uint64_t>(page_size));
  return exec(fmt::format("PRAGMA max_page_count = {}", pages).c_str());
}

}  // namespace cadre::reorg::raft
