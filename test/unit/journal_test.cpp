// Journals: what was appended survives a crash (kill -9) and a replica recovers to the same state.
#include "cadre/reorg/journal.hpp"

#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>

#include <gtest/gtest.h>

#include "cadre/reorg/codec.hpp"
#include "cadre/reorg/journal/sqlite_journal.hpp"
#include "cadre/testing/models.hpp"

namespace cadre::reorg {
namespace {

Organization org() { return testing::watch_and_go_org(); }

ReplicaLog started() {
  ControlComponent cc{org()};
  EXPECT_TRUE(cc.add_agent(Agent{AgentId{"r1"}, {AgentTypeId{"Robot"}}, {{CapabilityId{"move"}, 1.0}}, {}}));
  ReplicaLog log{std::move(cc)};
  EXPECT_TRUE(log.start());
  return log;
}

std::string temp_db(const std::string& name) {
  const auto path = std::filesystem::path{::testing::TempDir()} / (name + "-" + std::to_string(::getpid()) + ".db");
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + suffix);
  return path.string();
}

void run_some(ReplicaLog& log, Journal& j, std::uint64_t from, std::uint64_t to) {
  for (std::uint64_t seq = from; seq <= to; ++seq) {
    auto r = log.submit({"bridge/r1", seq, AppEvent{EventClassId{"go"}, {{"n", static_cast<std::int64_t>(seq)}}, GoalId{2}}}, 1);
    ASSERT_TRUE(j.append(r.logged));
  }
}

TEST(SqliteJournal, ReopenedJournalRecoversTheSameStateAndWatermarks) {
  const std::string path = temp_db("reopen");
  ReplicaLog log = started();
  {
    auto j = SqliteJournal::open(path);
    ASSERT_TRUE(j) << j.error().message;
    ASSERT_TRUE((*j)->save_snapshot(log.snapshot(), 1));
    run_some(log, **j, 1, 5);
  }
  auto j = SqliteJournal::open(path);
  ASSERT_TRUE(j);
  auto recovered = (*j)->load();
  ASSERT_TRUE(recovered) << recovered.error().message;
  EXPECT_EQ(recovered->entries.size(), 5u);
  EXPECT_EQ(recovered->epoch, 1u);
  auto back = recover(org(), std::move(*recovered));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(encode(back->control().state()), encode(log.control().state()));
  EXPECT_EQ(back->watermarks(), log.watermarks());
  EXPECT_EQ(back->last_index(), log.last_index());
}

TEST(SqliteJournal, RecoveryReasonsAboutABatchTheJournalEndsIn) {
  const std::string path = temp_db("open-batch");
  ReplicaLog log = started();
  {
    auto j = SqliteJournal::open(path);
    ASSERT_TRUE(j) << j.error().message;
    ASSERT_TRUE((*j)->save_snapshot(log.snapshot(), 1));
    log.open_batch();
    run_some(log, **j, 1, 3);  // journaled, then the replica stops before closing the batch
  }
  (void)log.close_batch();    // what the replica would have done (and what a new primary does)
  auto j = SqliteJournal::open(path);
  ASSERT_TRUE(j);
  auto recovered = (*j)->load();
  ASSERT_TRUE(recovered) << recovered.error().message;
  ASSERT_EQ(recovered->entries.size(), 3u);
  EXPECT_FALSE(recovered->entries.back().closes_batch);
  auto back = recover(org(), std::move(*recovered));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_FALSE(back->batch_open());
  EXPECT_EQ(encode(back->control().state()), encode(log.control().state()));
}

TEST(SqliteJournal, WhatAnAppendReturnedSurvivesKillNine) {
  const std::string path = temp_db("kill9");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ReplicaLog log = started();
    auto j = SqliteJournal::open(path);
    if (!j || !(*j)->save_snapshot(log.snapshot(), 3)) ::_exit(3);
    for (std::uint64_t seq = 1; seq <= 20; ++seq) {
      auto r = log.submit({"bridge/r1", seq, AppEvent{EventClassId{"go"}, {{"n", static_cast<std::int64_t>(seq)}}, GoalId{2}}}, 3);
      if (!(*j)->append(r.logged)) ::_exit(4);
    }
    ::kill(::getpid(), SIGKILL);  // no destructor, no close: as if killed
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);
  auto j = SqliteJournal::open(path);
  ASSERT_TRUE(j);
  auto recovered = (*j)->load();
  ASSERT_TRUE(recovered);
  EXPECT_EQ(recovered->entries.size(), 20u);
  auto back = recover(org(), std::move(*recovered));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->watermark("bridge/r1"), 20u);
}

TEST(SqliteJournal, SnapshotReplacesTheEntriesItCovers) {
  const std::string path = temp_db("snap");
  ReplicaLog log = started();
  auto j = SqliteJournal::open(path);
  ASSERT_TRUE(j);
  ASSERT_TRUE((*j)->save_snapshot(log.snapshot(), 1));
  run_some(log, **j, 1, 4);
  ASSERT_TRUE((*j)->save_snapshot(log.snapshot(), 2));
  run_some(log, **j, 5, 6);
  auto r = (*j)->load();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->entries.size(), 2u);
  EXPECT_EQ(r->snapshot->last_index, 4u);
  EXPECT_EQ(r->epoch, 2u);
}

TEST(SqliteJournal, UnopenablePathAndCorruptDocumentAreErrors) {
  auto bad = SqliteJournal::open("/nonexistent-dir/x/y.db");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kIo);
  const std::string path = temp_db("corrupt");
  {
    auto j = SqliteJournal::open(path);
    ASSERT_TRUE(j);
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "INSERT INTO entries (idx, doc) VALUES (1, '{not json')", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  auto j = SqliteJournal::open(path);
  ASSERT_TRUE(j);
  auto r = (*j)->load();
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("entry 1"), std::string::npos);
}

// The journal's document of an entry is the same with or without the input's JSON text kept
// from intake or the wire (encode_text puts the kept text in instead of encoding the input again).
TEST(JournalCodec, EntryTextIsTheEncodedDocumentWhetherTheInputTextIsKeptOrNot) {
  ReplicaLog log = started();
  auto r = log.submit({"bridge/\"r1\"", 1, AppEvent{EventClassId{"go"}, {{"n", std::int64_t{7}}}, GoalId{2}}}, 3);
  ASSERT_EQ(r.logged.size(), 1U);
  LogEntry kept = r.logged.front();
  EXPECT_FALSE(kept.input_json.empty()) << "intake encodes the input once";
  LogEntry bare = kept;
  bare.input_json.clear();
  bare.closes_batch = !kept.closes_batch;
  kept.closes_batch = bare.closes_batch;
  EXPECT_EQ(encode_text(kept), encode(kept).dump());
  EXPECT_EQ(encode_text(bare), encode(bare).dump());
  auto back = decode_log_entry(nlohmann::json::parse(encode_text(kept)));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->envelope.source, kept.envelope.source);
  EXPECT_EQ(back->index, kept.index);
  EXPECT_EQ(back->epoch, 3U);
  EXPECT_EQ(encode(back->envelope.input), encode(kept.envelope.input));
  // The kept text is what is written, as it is: a replica journals what it received.
  bare.input_json = R"({"kind": "agent_lost", "agent": "r9"})";
  EXPECT_NE(encode_text(bare).find(bare.input_json), std::string::npos);
}

TEST(MemoryJournal, InjectedFailureIsReportedOnce) {
  MemoryJournal j;
  ReplicaLog log = started();
  auto r = log.submit({"s", 1, AgentLost{AgentId{"r1"}}}, 1);
  j.fail_next_append = true;
  EXPECT_FALSE(j.append(r.logged));
  EXPECT_TRUE(j.append(r.logged));
  EXPECT_FALSE(recover(org(), *j.load()));  // no snapshot yet
}

}  // namespace
}  // namespace cadre::reorg
