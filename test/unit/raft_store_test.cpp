// RaftStore (services/reorg/raft/include/cadre/reorg/raft/store.hpp): one contract suite run over
// both implementations (MemoryRaftStore, SqliteRaftStore), then what only one of them has: the
// memory store's fault injection and copy(), the SQLite store's durability across processes,
// its refusal of files that are not a cadre raft store, row checks, disk full and goal archive.
#include "cadre/reorg/raft/store.hpp"

#include <raft.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "cadre/reorg/journal/sqlite_raft_store.hpp"

namespace cadre::reorg::raft {
namespace {

namespace fs = std::filesystem;
using namespace std::string_literals;

// A directory of its own under /tmp for each test, removed (with what is in it) afterwards.
class TempDir {
 public:
  TempDir() {
    std::string name = "/tmp/cadre-raft-store-XXXXXX";
    if (::mkdtemp(name.data()) == nullptr) std::abort();
    path_ = name;
  }
  ~TempDir() {
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(path_, ec)) {
      if (e.is_directory(ec)) fs::permissions(e.path(), fs::perms::owner_all, fs::perm_options::add, ec);
    }
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

StoredEntry command(std::uint64_t term, std::string data) { return StoredEntry{term, RAFT_COMMAND, std::move(data)}; }

// n commands of `term`, with payloads that name their position.
std::vector<StoredEntry> commands(std::uint64_t term, std::size_t n, const std::string& tag = "c") {
  std::vector<StoredEntry> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(command(term, tag + std::to_string(i)));
  return out;
}

const std::string kConf = "conf\0\x01\xff"s;  // opaque to the store: configuration bytes with a NUL

// Bootstrapped, then commands of term 1 up to `last` (so entries 1..last).
void fill(RaftStore& s, std::uint64_t last) {
  ASSERT_TRUE(s.bootstrap(kConf));
  if (last > 1) {
    ASSERT_TRUE(s.append(2, commands(1, last - 1)));
  }
}

StoredSnapshot snapshot_at(std::uint64_t index, std::uint64_t term, std::string data = "fsm\0state"s) {
  return StoredSnapshot{index, term, kConf, 1, std::move(data)};
}

LoadedState loaded(RaftStore& s) {
  auto st = s.load();
  EXPECT_TRUE(st) << st.error().message;
  return st ? std::move(*st) : LoadedState{};
}

void expect_same(const LoadedState& a, const LoadedState& b) {
  EXPECT_EQ(a.term, b.term);
  EXPECT_EQ(a.voted_for, b.voted_for);
  EXPECT_EQ(a.snapshot, b.snapshot);
  EXPECT_EQ(a.start_index, b.start_index);
  EXPECT_EQ(a.entries, b.entries);
}

struct MemoryKind {
  static constexpr const char* kName = "Memory";
  static std::unique_ptr<RaftStore> make(const fs::path& /*dir*/) { return std::make_unique<MemoryRaftStore>(); }
};
struct SqliteKind {
  static constexpr const char* kName = "Sqlite";
  static std::unique_ptr<RaftStore> make(const fs::path& dir) {
    auto s = SqliteRaftStore::open((dir / "raft.db").string());
    EXPECT_TRUE(s) << s.error().message;
    if (!s) return nullptr;
    return std::move(*s);
  }
};
struct KindName {
  template <typename T>
  static std::string GetName(int /*i*/) {
    return T::kName;
  }
};

template <typename Kind>
class RaftStoreContract : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = Kind::make(dir_.path());
    ASSERT_NE(store_, nullptr);
  }
  RaftStore& store() { return *store_; }

  TempDir dir_;
  std::unique_ptr<RaftStore> store_;
};
using Kinds = ::testing::Types<MemoryKind, SqliteKind>;
TYPED_TEST_SUITE(RaftStoreContract, Kinds, KindName);

TYPED_TEST(RaftStoreContract, FreshStoreLoadsNoTermNoVoteNoSnapshotAndNoEntries) {
  const LoadedState st = loaded(this->store());
  EXPECT_EQ(st.term, 0U);
  EXPECT_EQ(st.voted_for, 0U);
  EXPECT_FALSE(st.snapshot);
  EXPECT_EQ(st.start_index, 1U);
  EXPECT_TRUE(st.entries.empty());
  EXPECT_EQ(this->store().entry_count(), 0U);
  auto snap = this->store().get_snapshot();
  ASSERT_TRUE(snap);
  EXPECT_FALSE(*snap);
}

TYPED_TEST(RaftStoreContract, BootstrapWritesEntryOneAsAChangeOfTermOne) {
  ASSERT_TRUE(this->store().bootstrap(kConf));
  const LoadedState st = loaded(this->store());
  EXPECT_EQ(st.term, 1U);  // as libraft's own io: the bootstrapped server starts in term 1
  EXPECT_EQ(st.voted_for, 0U);
  EXPECT_EQ(st.start_index, 1U);
  ASSERT_EQ(st.entries.size(), 1U);
  EXPECT_EQ(st.entries[0], (StoredEntry{1, RAFT_CHANGE, kConf}));
  EXPECT_EQ(this->store().entry_count(), 1U);
}

TYPED_TEST(RaftStoreContract, BootstrapOfAStoreThatIsNotNewIsAConflict) {
  ASSERT_TRUE(this->store().bootstrap(kConf));
  auto again = this->store().bootstrap("other");
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, ErrorCode::kConflict);
  const LoadedState st = loaded(this->store());
  ASSERT_EQ(st.entries.size(), 1U);
  EXPECT_EQ(st.entries[0].data, kConf);
}

TYPED_TEST(RaftStoreContract, BootstrapAfterATermWasSetIsAConflict) {
  ASSERT_TRUE(this->store().set_term(4));
  auto boot = this->store().bootstrap(kConf);
  ASSERT_FALSE(boot);
  EXPECT_EQ(boot.error().code, ErrorCode::kConflict);
  EXPECT_TRUE(loaded(this->store()).entries.empty());
}

TYPED_TEST(RaftStoreContract, SetTermClearsTheVote) {
  ASSERT_TRUE(this->store().set_term(2));
  ASSERT_TRUE(this->store().set_vote(3));
  LoadedState st = loaded(this->store());
  EXPECT_EQ(st.term, 2U);
  EXPECT_EQ(st.voted_for, 3U);
  ASSERT_TRUE(this->store().set_term(3));
  st = loaded(this->store());
  EXPECT_EQ(st.term, 3U);
  EXPECT_EQ(st.voted_for, 0U);
}

TYPED_TEST(RaftStoreContract, LargeTermAndServerIdRoundTrip) {
  const std::uint64_t big = (std::uint64_t{1} << 63) + 5;  // above int64's range
  ASSERT_TRUE(this->store().set_term(big));
  ASSERT_TRUE(this->store().set_vote(big + 1));
  const LoadedState st = loaded(this->store());
  EXPECT_EQ(st.term, big);
  EXPECT_EQ(st.voted_for, big + 1);
}

TYPED_TEST(RaftStoreContract, AppendedEntriesLoadBackInIndexOrderWithTheirBytes) {
  ASSERT_TRUE(this->store().bootstrap(kConf));
  std::string big(100000, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 7);
  const std::vector<StoredEntry> batch{command(1, "a\0b\0"s), StoredEntry{2, RAFT_BARRIER, ""}, command(2, big),
                                       StoredEntry{2, RAFT_CHANGE, "\xff\xfe"s}};
  ASSERT_TRUE(this->store().append(2, batch));
  ASSERT_TRUE(this->store().append(6, commands(3, 2)));
  const LoadedState st = loaded(this->store());
  EXPECT_EQ(st.start_index, 1U);
  ASSERT_EQ(st.entries.size(), 7U);
  EXPECT_EQ(st.entries[1], batch[0]);
  EXPECT_EQ(st.entries[1].data.size(), 4U);
  EXPECT_EQ(st.entries[2], batch[1]);
  EXPECT_EQ(st.entries[3], batch[2]);
  EXPECT_EQ(st.entries[4], batch[3]);
  EXPECT_EQ(st.entries[5], command(3, "c0"));
  EXPECT_EQ(st.entries[6], command(3, "c1"));
  EXPECT_EQ(this->store().entry_count(), 7U);
}

TYPED_TEST(RaftStoreContract, AppendNotAtTheNextIndexIsAConflictAndWritesNothing) {
  fill(this->store(), 3);
  const LoadedState before = loaded(this->store());
  for (std::uint64_t at : {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{3}, std::uint64_t{5}}) {
    auto r = this->store().append(at, commands(2, 3));
    ASSERT_FALSE(r) << "append at " << at;
    EXPECT_EQ(r.error().code, ErrorCode::kConflict) << r.error().message;
  }
  expect_same(loaded(this->store()), before);
  ASSERT_TRUE(this->store().append(4, commands(2, 1)));
  EXPECT_EQ(this->store().entry_count(), 4U);
}

TYPED_TEST(RaftStoreContract, FirstAppendToANewStoreMustBeAtIndexOne) {
  auto r = this->store().append(2, commands(1, 1));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kConflict);
  ASSERT_TRUE(this->store().append(1, commands(1, 2)));
  EXPECT_EQ(loaded(this->store()).entries, commands(1, 2));
}

TYPED_TEST(RaftStoreContract, TruncateInTheMiddleDeletesThatEntryAndEveryLaterOne) {
  fill(this->store(), 5);
  ASSERT_TRUE(this->store().truncate(3));
  LoadedState st = loaded(this->store());
  ASSERT_EQ(st.entries.size(), 2U);
  EXPECT_EQ(st.entries[1], command(1, "c0"));
  // The log goes on from the truncation point.
  ASSERT_TRUE(this->store().append(3, commands(2, 1, "new")));
  st = loaded(this->store());
  ASSERT_EQ(st.entries.size(), 3U);
  EXPECT_EQ(st.entries[2], command(2, "new0"));
}

TYPED_TEST(RaftStoreContract, TruncateAtTheLastEntryDeletesOnlyIt) {
  fill(this->store(), 5);
  ASSERT_TRUE(this->store().truncate(5));
  const LoadedState st = loaded(this->store());
  ASSERT_EQ(st.entries.size(), 4U);
  EXPECT_EQ(st.entries[3], command(1, "c2"));
}

TYPED_TEST(RaftStoreContract, TruncatePastTheEndChangesNothing) {
  fill(this->store(), 5);
  const LoadedState before = loaded(this->store());
  ASSERT_TRUE(this->store().truncate(6));
  ASSERT_TRUE(this->store().truncate(1000));
  expect_same(loaded(this->store()), before);
}

TYPED_TEST(RaftStoreContract, TruncateAtOneEmptiesTheLogAndTheNextAppendIsAtOne) {
  fill(this->store(), 3);
  ASSERT_TRUE(this->store().truncate(1));
  const LoadedState st = loaded(this->store());
  EXPECT_TRUE(st.entries.empty());
  EXPECT_EQ(st.start_index, 1U);
  EXPECT_EQ(st.term, 1U);  // term and vote are not the log's
  EXPECT_FALSE(this->store().append(2, commands(1, 1)));
  EXPECT_TRUE(this->store().append(1, commands(1, 1)));
}

TYPED_TEST(RaftStoreContract, TruncateAtIndexZeroIsInvalid) {
  fill(this->store(), 2);
  auto r = this->store().truncate(0);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
  EXPECT_EQ(this->store().entry_count(), 2U);
}

TYPED_TEST(RaftStoreContract, InstalledSnapshotDeletesEveryEntryAndTheLogGoesOnAfterIt) {
  fill(this->store(), 5);
  const StoredSnapshot snap = snapshot_at(8, 2);
  ASSERT_TRUE(this->store().put_snapshot(snap, 0));
  LoadedState st = loaded(this->store());
  EXPECT_TRUE(st.entries.empty());
  EXPECT_EQ(st.start_index, 9U);
  EXPECT_EQ(st.snapshot, snap);
  EXPECT_EQ(this->store().entry_count(), 0U);
  auto early = this->store().append(8, commands(2, 1));
  ASSERT_FALSE(early);
  EXPECT_EQ(early.error().code, ErrorCode::kConflict);
  ASSERT_TRUE(this->store().append(9, commands(3, 2)));
  st = loaded(this->store());
  EXPECT_EQ(st.start_index, 9U);
  EXPECT_EQ(st.entries, commands(3, 2));
}

TYPED_TEST(RaftStoreContract, InstalledSnapshotBehindTheLogStillDeletesEveryEntry) {
  fill(this->store(), 10);
  ASSERT_TRUE(this->store().put_snapshot(snapshot_at(4, 1), 0));
  const LoadedState st = loaded(this->store());
  EXPECT_TRUE(st.entries.empty());
  EXPECT_EQ(st.start_index, 5U);
}

TYPED_TEST(RaftStoreContract, LocalSnapshotKeepsTheTrailingEntries) {
  fill(this->store(), 10);
  const LoadedState before = loaded(this->store());
  ASSERT_TRUE(this->store().put_snapshot(snapshot_at(8, 1), 3));  // deletes 1..5
  const LoadedState st = loaded(this->store());
  EXPECT_EQ(st.start_index, 6U);
  ASSERT_EQ(st.entries.size(), 5U);
  EXPECT_EQ(st.entries, std::vector<StoredEntry>(before.entries.begin() + 5, before.entries.end()));
  EXPECT_EQ(st.snapshot, snapshot_at(8, 1));
  ASSERT_TRUE(this->store().append(11, commands(1, 1)));
}

TYPED_TEST(RaftStoreContract, TruncatingEveryKeptEntryLeavesTheLogGoingOnAfterTheSnapshot) {
  fill(this->store(), 10);
  ASSERT_TRUE(this->store().put_snapshot(snapshot_at(8, 1), 3));  // keeps 6..10
  ASSERT_TRUE(this->store().truncate(6));
  const LoadedState st = loaded(this->store());
  EXPECT_TRUE(st.entries.empty());
  EXPECT_EQ(st.start_index, 9U);
  EXPECT_FALSE(this->store().append(6, commands(1, 1)));
  EXPECT_TRUE(this->store().append(9, commands(1, 1)));
}

TYPED_TEST(RaftStoreContract, LocalSnapshotWithMoreTrailingThanEntriesDeletesNone) {
  fill(this->store(), 4);
  ASSERT_TRUE(this->store().put_snapshot(snapshot_at(4, 1), 4));
  ASSERT_TRUE(this->store().put_snapshot(snapshot_at(4, 1), 100));
  const LoadedState st = loaded(this->store());
  EXPECT_EQ(st.start_index, 1U);
  EXPECT_EQ(st.entries.size(), 4U);
}

TYPED_TEST(RaftStoreContract, ANewSnapshotReplacesTheOldOne) {
  fill(this->store(), 10);
  ASSERT_TRUE(this->store().put_snapshot(snapshot_at(4, 1, "old"), 2));
  const StoredSnapshot newer{8, 1, "conf2", 6, "new\0"s};
  ASSERT_TRUE(this->store().put_snapshot(newer, 2));
  auto got = this->store().get_snapshot();
  ASSERT_TRUE(got) << got.error().message;
  EXPECT_EQ(*got, newer);
  const LoadedState st = loaded(this->store());
  EXPECT_EQ(st.snapshot, newer);
  EXPECT_EQ(st.start_index, 7U);
  EXPECT_EQ(st.entries.size(), 4U);
}

TYPED_TEST(RaftStoreContract, GetSnapshotReturnsItsBytesExactly) {
  std::string data(70000, '\0');
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<char>(255 - i % 256);
  const StoredSnapshot s{12, 3, "\0c\0"s, 11, data};
  ASSERT_TRUE(this->store().put_snapshot(s, 0));
  auto got = this->store().get_snapshot();
  ASSERT_TRUE(got);
  ASSERT_TRUE(*got);
  EXPECT_EQ(**got, s);
  // An empty snapshot (a new FSM) is still a snapshot.
  ASSERT_TRUE(this->store().put_snapshot(StoredSnapshot{13, 3, "", 0, ""}, 0));
  got = this->store().get_snapshot();
  ASSERT_TRUE(got && *got);
  EXPECT_EQ(**got, (StoredSnapshot{13, 3, "", 0, ""}));
}

TYPED_TEST(RaftStoreContract, RecoverAppendsAChangeEntryOfTheLastTerm) {
  fill(this->store(), 1);
  ASSERT_TRUE(this->store().set_term(3));
  ASSERT_TRUE(this->store().append(2, commands(3, 2)));
  ASSERT_TRUE(this->store().recover("forced"));
  const LoadedState st = loaded(this->store());
  ASSERT_EQ(st.entries.size(), 4U);
  EXPECT_EQ(st.entries[3], (StoredEntry{3, RAFT_CHANGE, "forced"}));
  EXPECT_EQ(st.term, 3U);
}

TYPED_TEST(RaftStoreContract, RecoverOnASnapshotOnlyStoreAppendsRightAfterTheSnapshot) {
  ASSERT_TRUE(this->store().put_snapshot(snapshot_at(20, 4), 0));
  ASSERT_TRUE(this->store().recover("forced"));
  const LoadedState st = loaded(this->store());
  EXPECT_EQ(st.start_index, 21U);
  ASSERT_EQ(st.entries.size(), 1U);
  EXPECT_EQ(st.entries[0], (StoredEntry{4, RAFT_CHANGE, "forced"}));
}

TYPED_TEST(RaftStoreContract, RecoverOnANewStoreIsAConflict) {
  auto r = this->store().recover("forced");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kConflict);
  EXPECT_TRUE(loaded(this->store()).entries.empty());
}

TYPED_TEST(RaftStoreContract, AppendWithNoEntriesAtTheNextIndexChangesNothing) {
  fill(this->store(), 2);
  ASSERT_TRUE(this->store().append(3, {}));
  EXPECT_EQ(this->store().entry_count(), 2U);
}

// ---- MemoryRaftStore only ----

TEST(MemoryRaftStore, InjectedFailureFailsTheNextMutatingCallOnceAndChangesNothing) {
  const std::vector<std::pair<const char*, std::function<Result<void>(MemoryRaftStore&)>>> calls{
      {"bootstrap", [](MemoryRaftStore& s) { return s.bootstrap("x"); }},
      {"recover", [](MemoryRaftStore& s) { return s.recover("x"); }},
      {"set_term", [](MemoryRaftStore& s) { return s.set_term(9); }},
      {"set_vote", [](MemoryRaftStore& s) { return s.set_vote(2); }},
      {"append", [](MemoryRaftStore& s) { return s.append(4, commands(1, 1)); }},
      {"truncate", [](MemoryRaftStore& s) { return s.truncate(2); }},
      {"put_snapshot", [](MemoryRaftStore& s) { return s.put_snapshot(snapshot_at(2, 1), 0); }},
  };
  for (const auto& [name, call] : calls) {
    SCOPED_TRACE(name);
    MemoryRaftStore s;
    if (std::string{name} == "bootstrap") {
      ASSERT_TRUE(s.set_term(0));
    } else {
      fill(s, 3);
      ASSERT_TRUE(s.set_vote(1));
    }
    const LoadedState before = loaded(s);
    s.fail_next = true;
    auto r = call(s);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::kIo);
    EXPECT_FALSE(s.fail_next);
    expect_same(loaded(s), before);
    EXPECT_TRUE(call(s)) << "only the next call fails";
  }
}

TEST(MemoryRaftStore, CopyIsIndependentOfTheOriginal) {
  MemoryRaftStore s;
  fill(s, 3);
  auto c = s.copy();
  ASSERT_TRUE(s.append(4, commands(2, 2)));
  ASSERT_TRUE(s.set_term(5));
  const LoadedState copied = loaded(*c);
  EXPECT_EQ(copied.entries.size(), 3U);
  EXPECT_EQ(copied.term, 1U);
  EXPECT_EQ(loaded(s).entries.size(), 5U);
}

// ---- SqliteRaftStore only ----

class SqliteRaftStoreTest : public ::testing::Test {
 protected:
  [[nodiscard]] std::string db() const { return (dir_.path() / "raft.db").string(); }
  std::unique_ptr<SqliteRaftStore> open_ok(const std::string& path) {
    auto s = SqliteRaftStore::open(path);
    EXPECT_TRUE(s) << s.error().message;
    return s ? std::move(*s) : nullptr;
  }
  // Another connection's SQL on the file (the store must be closed), to damage it on purpose.
  static void raw_exec(const std::string& path, const std::string& sql) {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &h), SQLITE_OK);
    char* err = nullptr;
    const int rc = sqlite3_exec(h, sql.c_str(), nullptr, nullptr, &err);
    const std::string msg = err != nullptr ? err : "";
    sqlite3_free(err);
    sqlite3_close(h);
    ASSERT_EQ(rc, SQLITE_OK) << sql << ": " << msg;
  }
  // A store at db() with entries 1..5, term 2, a vote, and a local snapshot at 3 keeping 2.
  void make_store() {
    auto s = open_ok(db());
    ASSERT_NE(s, nullptr);
    fill(*s, 5);
    ASSERT_TRUE(s->set_term(2));
    ASSERT_TRUE(s->set_vote(7));
    ASSERT_TRUE(s->put_snapshot(snapshot_at(3, 1), 2));  // keeps 2..5
  }

  TempDir dir_;
};

TEST_F(SqliteRaftStoreTest, ReopenedStoreLoadsWhatWasWritten) {
  LoadedState before;
  {
    auto s = open_ok(db());
    ASSERT_NE(s, nullptr);
    fill(*s, 6);
    ASSERT_TRUE(s->set_term(4));
    ASSERT_TRUE(s->set_vote(2));
    ASSERT_TRUE(s->put_snapshot(snapshot_at(5, 1), 2));
    ASSERT_TRUE(s->append(7, std::vector{command(4, "x\0y"s)}));
    before = loaded(*s);
  }
  auto s = open_ok(db());
  ASSERT_NE(s, nullptr);
  const LoadedState after = loaded(*s);
  expect_same(after, before);
  EXPECT_EQ(after.start_index, 4U);
  EXPECT_EQ(after.entries.size(), 4U);
  EXPECT_EQ(after.voted_for, 2U);
}

// The raft log peaks while snapshots lag behind a burst; afterwards the file gives the freed
// pages back (auto_vacuum=INCREMENTAL, up to kReclaimPages per snapshot) instead of keeping the
// peak for ever. Without the reclaim the file stays at its peak (free pages only reused).
TEST_F(SqliteRaftStoreTest, AfterABurstTheFileShrinksBackToItsLiveData) {
  const auto file_bytes = [&] {
    std::error_code ec;
    return std::filesystem::file_size(db(), ec);  // the store is closed: WAL checkpointed and gone
  };
  const std::string kilobyte(1024, 'x');
  std::uint64_t last = 1;
  {
    auto s = open_ok(db());
    ASSERT_NE(s, nullptr);
    ASSERT_TRUE(s->bootstrap(kConf));
    std::vector<StoredEntry> burst;
    for (int i = 0; i < 6000; ++i) burst.push_back(command(1, kilobyte));  // about 6.5 MiB
    ASSERT_TRUE(s->append(2, burst));
    last = 1 + burst.size();
  }
  const auto peak = file_bytes();
  ASSERT_GT(peak, 6u << 20);
  {
    raw_exec(db(), "SELECT 1");  // readable by another connection
    auto s = open_ok(db());
    ASSERT_NE(s, nullptr);
    // Steady traffic after the burst: small batches, a snapshot after each (as libraft's
    // threshold does), each deleting what it covers.
    for (int round = 0; round < 8; ++round) {
      ASSERT_TRUE(s->append(last + 1, std::vector{command(1, kilobyte), command(1, kilobyte)}));
      last += 2;
      ASSERT_TRUE(s->put_snapshot(snapshot_at(last, 1), 0));
    }
  }
  const auto after = file_bytes();
  EXPECT_LT(after, peak / 4) << "peak " << peak << " bytes, after the snapshots " << after;
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db().c_str(), &h), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(h, "PRAGMA auto_vacuum", -1, &st, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(st, 0), 2);  // INCREMENTAL
  sqlite3_finalize(st);
  sqlite3_close(h);
}

TEST_F(SqliteRaftStoreTest, WhatAChildAppendedSurvivesItsExitWithoutClosing) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto s = SqliteRaftStore::open(db());
    if (!s || !(*s)->bootstrap(kConf) || !(*s)->set_term(3) || !(*s)->set_vote(2)) ::_exit(3);
    for (std::uint64_t i = 2; i <= 50; ++i) {
      if (!(*s)->append(i, std::vector{command(3, "e" + std::to_string(i))})) ::_exit(4);
    }
    ::_exit(0);  // no destructor, no sqlite3_close, no checkpoint: only the WAL holds the data
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  auto s = open_ok(db());
  ASSERT_NE(s, nullptr);
  const LoadedState st = loaded(*s);
  EXPECT_EQ(st.term, 3U);
  EXPECT_EQ(st.voted_for, 2U);
  ASSERT_EQ(st.entries.size(), 50U);
  EXPECT_EQ(st.entries[49], command(3, "e50"));
}

TEST_F(SqliteRaftStoreTest, ChildKilledWithSigkillLosesNothingItWasToldIsWritten) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto s = SqliteRaftStore::open(db());
    if (!s || !(*s)->bootstrap(kConf)) ::_exit(3);
    for (std::uint64_t i = 2; i <= 20; ++i) {
      if (!(*s)->append(i, commands(1, 1))) ::_exit(4);
    }
    ::kill(::getpid(), SIGKILL);
    ::_exit(5);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);
  auto s = open_ok(db());
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(loaded(*s).entries.size(), 20U);
}

TEST_F(SqliteRaftStoreTest, MissingDirectoryIsAnErrorThatSaysSo) {
  auto s = SqliteRaftStore::open((dir_.path() / "no" / "such" / "raft.db").string());
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kIo);
  EXPECT_NE(s.error().message.find("does not exist"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("raft.db"), std::string::npos) << s.error().message;
}

// Root ignores mode bits; the test then runs the open as user and group "nobody" (effective ids
// only, and back), so that the directory's mode is what it meets.
class Unprivileged {
 public:
  Unprivileged() {
    if (::geteuid() != 0) return;
    gid_dropped_ = ::setegid(65534) == 0;
    uid_dropped_ = gid_dropped_ && ::seteuid(65534) == 0;
  }
  ~Unprivileged() {
    if (uid_dropped_ && ::seteuid(0) != 0) std::abort();
    if (gid_dropped_ && ::setegid(0) != 0) std::abort();
  }
  Unprivileged(const Unprivileged&) = delete;
  Unprivileged& operator=(const Unprivileged&) = delete;
  [[nodiscard]] bool effective() const { return uid_dropped_ || ::geteuid() != 0; }

 private:
  bool gid_dropped_ = false;
  bool uid_dropped_ = false;
};

constexpr fs::perms kReadSearch = fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                                  fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec;

TEST_F(SqliteRaftStoreTest, ReadOnlyDirectoryIsAnErrorThatSaysSo) {
  const fs::path ro = dir_.path() / "ro";
  fs::create_directory(ro);
  fs::permissions(dir_.path(), kReadSearch | fs::perms::owner_write);
  fs::permissions(ro, kReadSearch);
  Result<std::unique_ptr<SqliteRaftStore>> s = std::unexpected(Error{});
  {
    Unprivileged as_user;
    ASSERT_TRUE(as_user.effective()) << "cannot drop root's privileges here";
    s = SqliteRaftStore::open((ro / "raft.db").string());
  }
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kIo);
  EXPECT_NE(s.error().message.find("is not writable"), std::string::npos) << s.error().message;
  EXPECT_FALSE(fs::exists(ro / "raft.db"));
}

TEST_F(SqliteRaftStoreTest, StoreInADirectoryMadeReadOnlyIsAnErrorThatSaysSo) {
  const fs::path ro = dir_.path() / "ro";
  fs::create_directory(ro);
  {
    auto s = open_ok((ro / "raft.db").string());
    ASSERT_NE(s, nullptr);
    fill(*s, 2);
  }
  fs::permissions(dir_.path(), kReadSearch | fs::perms::owner_write);
  fs::permissions(ro / "raft.db", fs::perms::all);  // the file is writable: only the directory is not
  fs::permissions(ro, kReadSearch);
  Result<std::unique_ptr<SqliteRaftStore>> s = std::unexpected(Error{});
  {
    Unprivileged as_user;
    ASSERT_TRUE(as_user.effective()) << "cannot drop root's privileges here";
    s = SqliteRaftStore::open((ro / "raft.db").string());  // it would have to create raft.db-wal
  }
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kIo);
  EXPECT_NE(s.error().message.find("is not writable"), std::string::npos) << s.error().message;
}

TEST_F(SqliteRaftStoreTest, ReadOnlyFileIsAnErrorThatSaysSo) {
  make_store();
  fs::permissions(dir_.path(), kReadSearch | fs::perms::all);  // the directory is writable for all
  fs::permissions(db(), fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  Result<std::unique_ptr<SqliteRaftStore>> s = std::unexpected(Error{});
  {
    Unprivileged as_user;
    ASSERT_TRUE(as_user.effective()) << "cannot drop root's privileges here";
    s = SqliteRaftStore::open(db());
  }
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kIo);
  EXPECT_NE(s.error().message.find("read-only"), std::string::npos) << s.error().message;
}

TEST_F(SqliteRaftStoreTest, FileThatIsNotADatabaseIsRefusedAndLeftAlone) {
  const std::string text(4096, 'x');
  { std::ofstream{db(), std::ios::binary} << text; }
  auto s = SqliteRaftStore::open(db());
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(s.error().message.find("not a cadre journal"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find(db()), std::string::npos) << s.error().message;
  std::ifstream in{db(), std::ios::binary};
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>{in}, {}), text);
}

TEST_F(SqliteRaftStoreTest, JournalOfTheOldProtocolIsRefusedWithAMoveItAwayMessage) {
  // The old replication protocol's journal, with the schema it wrote (WAL, three tables).
  raw_exec(db(),
           "PRAGMA journal_mode=WAL; CREATE TABLE entries (idx INTEGER PRIMARY KEY, doc TEXT NOT NULL);"
           "CREATE TABLE snapshot (id INTEGER PRIMARY KEY CHECK (id = 1), doc TEXT NOT NULL);"
           "CREATE TABLE meta (key TEXT PRIMARY KEY, value INTEGER NOT NULL);");
  auto s = SqliteRaftStore::open(db());
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(s.error().message.find("old replication protocol"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("move it away"), std::string::npos) << s.error().message;
}

TEST_F(SqliteRaftStoreTest, ForeignDatabaseIsRefused) {
  raw_exec(db(), "CREATE TABLE customers (id INTEGER PRIMARY KEY, name TEXT)");
  auto s = SqliteRaftStore::open(db());
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(s.error().message.find("customers"), std::string::npos) << s.error().message;
}

TEST_F(SqliteRaftStoreTest, UnknownSchemaVersionIsRefused) {
  make_store();
  raw_exec(db(), "UPDATE cadre_schema SET version = 2 WHERE name = 'raft'");
  auto s = SqliteRaftStore::open(db());
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(s.error().message.find("version"), std::string::npos) << s.error().message;
}

TEST_F(SqliteRaftStoreTest, MissingTableIsRefusedNotRecreated) {
  make_store();
  raw_exec(db(), "DROP TABLE raft_entries");
  auto s = SqliteRaftStore::open(db());
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("raft_entries"), std::string::npos) << s.error().message;
}

TEST_F(SqliteRaftStoreTest, CorruptEntryRowIsAnErrorNamingItsIndex) {
  struct Damage {
    const char* sql;
    const char* expected;
  };
  for (const Damage& d : {Damage{"UPDATE raft_entries SET term = 'one' WHERE idx = 3", "entry 3"},
                          Damage{"UPDATE raft_entries SET type = 300 WHERE idx = 4", "entry 4"},
                          Damage{"UPDATE raft_entries SET data = 'text' WHERE idx = 5", "entry 5"},
                          Damage{"UPDATE raft_snapshot SET data = 12", "snapshot at index 3"},
                          Damage{"UPDATE raft_meta SET vote = 'x'", "raft_meta"}}) {
    SCOPED_TRACE(d.sql);
    fs::remove(db());
    make_store();
    raw_exec(db(), d.sql);
    auto s = open_ok(db());
    ASSERT_NE(s, nullptr);
    auto st = s->load();
    ASSERT_FALSE(st);
    EXPECT_EQ(st.error().code, ErrorCode::kInvalidInput);
    EXPECT_NE(st.error().message.find(d.expected), std::string::npos) << st.error().message;
  }
}

TEST_F(SqliteRaftStoreTest, GapInTheLogIsAnErrorNamingTheMissingIndex) {
  make_store();  // snapshot at 3, entries 2..5
  raw_exec(db(), "DELETE FROM raft_entries WHERE idx = 4");
  auto s = open_ok(db());
  ASSERT_NE(s, nullptr);
  auto st = s->load();
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(st.error().message.find("entry 4 is missing"), std::string::npos) << st.error().message;
}

TEST_F(SqliteRaftStoreTest, LogThatDoesNotReachBackToTheSnapshotIsAnError) {
  make_store();  // snapshot at 3, entries 2..5
  raw_exec(db(), "DELETE FROM raft_entries WHERE idx <= 4");
  auto s = open_ok(db());
  ASSERT_NE(s, nullptr);
  auto st = s->load();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("entry 4 is missing"), std::string::npos) << st.error().message;
  raw_exec(db(), "DELETE FROM raft_snapshot");  // and without a snapshot the log must start at 1
  auto again = s->load();
  ASSERT_FALSE(again);
  EXPECT_NE(again.error().message.find("entry 1 is missing"), std::string::npos) << again.error().message;
}

TEST_F(SqliteRaftStoreTest, FullDiskIsAnErrorThatLeavesNothingPartialAndPassesWhenSpaceIsBack) {
  auto s = open_ok(db());
  ASSERT_NE(s, nullptr);
  fill(*s, 2);
  const StoredSnapshot small = snapshot_at(2, 1, "small");
  ASSERT_TRUE(s->put_snapshot(small, 2));
  const LoadedState before = loaded(*s);
  ASSERT_TRUE(s->set_size_limit(1));  // no page beyond those the file has
  const std::vector<StoredEntry> batch = commands(1, 200, std::string(2000, 'p'));
  auto r = s->append(3, batch);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  EXPECT_NE(r.error().message.find("the disk is full"), std::string::npos) << r.error().message;
  auto snap = s->put_snapshot(snapshot_at(2, 1, std::string(1 << 20, 's')), 0);
  ASSERT_FALSE(snap);
  EXPECT_NE(snap.error().message.find("the disk is full"), std::string::npos) << snap.error().message;
  expect_same(loaded(*s), before);  // neither half of put_snapshot (snapshot, deleting entries) happened
  EXPECT_EQ(s->entry_count(), 2U);
  ASSERT_TRUE(s->set_size_limit(0));
  ASSERT_TRUE(s->append(3, batch));
  EXPECT_EQ(s->entry_count(), 202U);
}

TEST_F(SqliteRaftStoreTest, GoalArchivePagesInIdOrderAndSurvivesReopen) {
  {
    auto s = open_ok(db());
    ASSERT_NE(s, nullptr);
    ASSERT_TRUE(s->archive_goals({{5, R"({"id":5})"}, {1, R"({"id":1})"}, {3, R"({"id":3})"}}));
  }
  auto s = open_ok(db());
  ASSERT_NE(s, nullptr);
  auto page = s->archived_goals(0, 2);
  ASSERT_TRUE(page) << page.error().message;
  EXPECT_EQ(*page, (std::vector<std::string>{R"({"id":1})", R"({"id":3})"}));
  page = s->archived_goals(3, 10);
  ASSERT_TRUE(page);
  EXPECT_EQ(*page, (std::vector<std::string>{R"({"id":5})"}));
  page = s->archived_goals(5, 10);
  ASSERT_TRUE(page);
  EXPECT_TRUE(page->empty());
  page = s->archived_goals(0, 0);
  ASSERT_TRUE(page);
  EXPECT_TRUE(page->empty());
}

TEST_F(SqliteRaftStoreTest, ArchivingAGoalAgainWithAnotherDocumentIsAConflictAndWritesNothing) {
  auto s = open_ok(db());
  ASSERT_NE(s, nullptr);
  ASSERT_TRUE(s->archive_goals({{3, "c"}}));
  ASSERT_TRUE(s->archive_goals({{3, "c"}})) << "the same document again is a no-op";
  auto r = s->archive_goals({{7, "g"}, {3, "other"}});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kConflict);
  EXPECT_NE(r.error().message.find("goal 3"), std::string::npos) << r.error().message;
  auto all = s->archived_goals(0, 10);
  ASSERT_TRUE(all);
  EXPECT_EQ(*all, std::vector<std::string>{"c"});
}

// Retention: the newest goals stay; the table never passes keep + slack (64 here); a reopened
// store (its count unknown) counts once and trims on the next batch; a failed batch trims nothing.
TEST_F(SqliteRaftStoreTest, GoalArchiveRetentionKeepsTheNewestGoalsWithinItsSlack) {
  auto rows = [](SqliteRaftStore& s) {
    auto all = s.archived_goals(0, 1'000'000);
    return all ? all->size() : std::size_t{0};
  };
  auto first_doc = [](SqliteRaftStore& s) {
    auto one = s.archived_goals(0, 1);
    return one && !one->empty() ? one->front() : std::string{};
  };
  {
    auto s = open_ok(db());
    ASSERT_NE(s, nullptr);
    std::uint64_t id = 0;
    for (int batch = 0; batch < 50; ++batch) {
      std::vector<std::pair<std::uint64_t, std::string>> docs;
      for (int i = 0; i < 10; ++i, ++id) docs.emplace_back(id + 1, fmt::format("g{}", id + 1));
      ASSERT_TRUE(s->archive_goals(docs));
    }
    EXPECT_EQ(rows(*s), 500U) << "no retention: every goal kept";
    s->set_archive_retention(100);
    for (int batch = 0; batch < 30; ++batch) {
      std::vector<std::pair<std::uint64_t, std::string>> docs;
      for (int i = 0; i < 10; ++i, ++id) docs.emplace_back(id + 1, fmt::format("g{}", id + 1));
      ASSERT_TRUE(s->archive_goals(docs));
      EXPECT_LE(rows(*s), 164U) << "after batch " << batch;
      EXPECT_GE(rows(*s), 100U) << "after batch " << batch;
    }
    // The newest are the ones kept: 800 was the last id.
    auto tail = s->archived_goals(700, 1000);
    ASSERT_TRUE(tail);
    EXPECT_EQ(tail->size(), 100U);
    EXPECT_EQ(tail->back(), "g800");
    const auto kept = rows(*s);
    auto r = s->archive_goals({{801, "g801"}, {800, "another"}});
    ASSERT_FALSE(r) << "goal 800 archived again with another document";
    EXPECT_EQ(rows(*s), kept) << "a failed batch writes and deletes nothing";
  }
  auto s = open_ok(db());
  ASSERT_NE(s, nullptr);
  s->set_archive_retention(10);
  ASSERT_TRUE(s->archive_goals({{801, "g801"}}));
  EXPECT_EQ(rows(*s), 10U) << "a reopened store counts its archive and trims it at once";
  EXPECT_EQ(first_doc(*s), "g792");
}

}  // namespace
}  // namespace cadre::reorg::raft
