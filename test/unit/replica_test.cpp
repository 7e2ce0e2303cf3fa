// Replica intake (exactly once, ordering), backup replay, snapshots and the election rule.
#include "cadre/reorg/replica.hpp"

#include <gtest/gtest.h>

#include "cadre/reorg/codec.hpp"
#include "cadre/testing/models.hpp"

namespace cadre::reorg {
namespace {

Organization org() { return testing::watch_and_go_org(); }

ReplicaLog started() {
  ControlComponent cc{org()};
  EXPECT_TRUE(cc.add_agent(Agent{AgentId{"r1"}, {AgentTypeId{"Robot"}}, {{CapabilityId{"move"}, 1.0}}, {}}));
  EXPECT_TRUE(cc.add_agent(Agent{AgentId{"r2"}, {AgentTypeId{"Robot"}}, {{CapabilityId{"move"}, 1.0}}, {}}));
  ReplicaLog log{std::move(cc)};
  EXPECT_TRUE(log.start());
  return log;
}

Envelope go(const std::string& source, std::uint64_t seq, std::int64_t n) {
  return {source, seq, AppEvent{EventClassId{"go"}, {{"n", n}}, GoalId{2}}};
}

std::size_t goals(const ReplicaLog& l) { return l.control().goals().instances().size(); }

TEST(ReplicaIntake, InputIsAppliedOnceAndItsDuplicateOnlyAcknowledged) {
  ReplicaLog log = started();
  const std::size_t before = goals(log);
  auto first = log.submit(go("bridge/r1", 1, 1), 1);
  EXPECT_EQ(first.what, Intake::kApplied);
  ASSERT_EQ(first.logged.size(), 1u);
  EXPECT_EQ(first.logged[0].index, 1u);
  auto again = log.submit(go("bridge/r1", 1, 1), 1);
  EXPECT_EQ(again.what, Intake::kDuplicate);
  EXPECT_TRUE(again.logged.empty());
  EXPECT_EQ(goals(log), before + 1);
  EXPECT_EQ(log.watermark("bridge/r1"), 1u);
}

TEST(ReplicaIntake, InputsAheadOfAGapWaitAndAreAppliedInOrderWhenItFills) {
  ReplicaLog log = started();
  EXPECT_EQ(log.submit(go("s", 3, 3), 1).what, Intake::kBuffered);
  EXPECT_EQ(log.submit(go("s", 2, 2), 1).what, Intake::kBuffered);
  EXPECT_EQ(log.watermark("s"), 0u);
  auto r = log.submit(go("s", 1, 1), 1);
  EXPECT_EQ(r.what, Intake::kApplied);
  ASSERT_EQ(r.logged.size(), 3u);
  for (std::uint64_t i = 0; i < 3; ++i) EXPECT_EQ(r.logged[i].envelope.seq, i + 1);
  EXPECT_EQ(log.watermark("s"), 3u);
}

TEST(ReplicaIntake, RejectedInputAdvancesTheWatermarkAndKeepsItsReason) {
  ReplicaLog log = started();
  auto r = log.submit({"console/op", 1, AgentLost{AgentId{"ghost"}}}, 1);
  EXPECT_EQ(r.what, Intake::kRejected);
  EXPECT_NE(r.reason.find("unknown agent 'ghost'"), std::string::npos);
  EXPECT_EQ(log.watermark("console/op"), 1u);
  EXPECT_EQ(log.rejection("console/op", 1), r.reason);
  EXPECT_EQ(log.last_index(), 1u);  // logged, so backups reject it the same way
}

TEST(ReplicaIntake, MalformedEnvelopesAreRefusedWithoutEnteringTheLog) {
  ReplicaLog log = started();
  EXPECT_EQ(log.submit(go("", 1, 1), 1).what, Intake::kRefused);
  EXPECT_EQ(log.submit(go("s", 0, 1), 1).what, Intake::kRefused);
  EXPECT_EQ(log.submit(go(std::string(300, 'x'), 1, 1), 1).what, Intake::kRefused);
  for (std::uint64_t seq = 2; seq < 2 + ReplicaLog::kMaxBufferedPerSource; ++seq) {
    ASSERT_EQ(log.submit(go("s", seq, 1), 1).what, Intake::kBuffered);
  }
  EXPECT_EQ(log.submit(go("s", 100000, 1), 1).what, Intake::kRefused);
  EXPECT_EQ(log.last_index(), 0u);
}

TEST(ReplicaReplay, BackupReplayingThePrimarysEntriesHoldsTheSameState) {
  ReplicaLog primary = started();
  ReplicaLog backup = started();
  std::vector<LogEntry> entries;
  for (std::uint64_t i = 1; i <= 5; ++i) {
    auto r = primary.submit(go("bridge/r" + std::to_string(i % 2), (i + 1) / 2, static_cast<std::int64_t>(i)), 1);
    entries.insert(entries.end(), r.logged.begin(), r.logged.end());
  }
  auto lost = primary.submit({"reorgd/a", 1, AgentLost{AgentId{"r1"}}}, 1);
  entries.insert(entries.end(), lost.logged.begin(), lost.logged.end());
  for (const auto& e : entries) ASSERT_TRUE(backup.replay(e));
  EXPECT_EQ(encode(backup.control().state()), encode(primary.control().state()));
  EXPECT_EQ(backup.watermarks(), primary.watermarks());
  EXPECT_EQ(backup.last_index(), primary.last_index());
}

TEST(ReplicaReplay, ABackupFlushesWhereThePrimaryClosedItsBatch) {
  ReplicaLog primary = started();
  ReplicaLog backup = started();
  primary.open_batch();
  std::vector<LogEntry> entries;
  for (std::uint64_t i = 1; i <= 4; ++i) {
    auto r = primary.submit(go("bridge/r1", i, static_cast<std::int64_t>(i)), 1);
    entries.insert(entries.end(), r.logged.begin(), r.logged.end());
  }
  EXPECT_TRUE(primary.batch_open());
  const StepReport closed = primary.close_batch();
  EXPECT_TRUE(closed.reorganized);
  EXPECT_FALSE(primary.batch_open());
  ASSERT_EQ(entries.size(), 4u);
  for (std::size_t i = 0; i + 1 < entries.size(); ++i) EXPECT_FALSE(entries[i].closes_batch) << i;
  EXPECT_TRUE(primary.entries_after(0).back().closes_batch);  // the kept tail has the boundary
  entries.back().closes_batch = true;                          // as the service sends it

  const auto assigned_before = backup.control().assignments();
  for (std::size_t i = 0; i + 1 < entries.size(); ++i) ASSERT_TRUE(backup.replay(entries[i]));
  EXPECT_TRUE(backup.batch_open());
  EXPECT_EQ(backup.control().assignments(), assigned_before);  // nothing reasoned about mid-batch
  auto last = backup.replay(entries.back());
  ASSERT_TRUE(last);
  EXPECT_TRUE(last->reorganized);
  EXPECT_FALSE(backup.batch_open());
  EXPECT_EQ(encode(backup.control().state()), encode(primary.control().state()));
}

TEST(ReplicaReplay, ABatchLeftOpenEndsBeforeTheNextEpochsFirstEntry) {
  // A primary of epoch 1 died after sending part of a batch; its successor (epoch 2) closed it
  // when it took over. A replica replaying both (e.g. from its journal) flushes at the same point.
  ReplicaLog old_primary = started();
  old_primary.open_batch();
  std::vector<LogEntry> entries;
  for (std::uint64_t i = 1; i <= 2; ++i) {
    auto r = old_primary.submit(go("s", i, static_cast<std::int64_t>(i)), 1);
    entries.insert(entries.end(), r.logged.begin(), r.logged.end());
  }
  ReplicaLog successor = started();
  for (const auto& e : entries) ASSERT_TRUE(successor.replay(e));
  ASSERT_TRUE(successor.batch_open());
  EXPECT_TRUE(successor.close_batch().reorganized);  // what a new primary does first
  auto next = successor.submit(go("s", 3, 3), 2);
  ASSERT_EQ(next.logged.size(), 1u);
  entries.push_back(next.logged[0]);

  ReplicaLog replayer = started();
  for (const auto& e : entries) ASSERT_TRUE(replayer.replay(e));
  EXPECT_FALSE(replayer.batch_open());
  EXPECT_EQ(encode(replayer.control().state()), encode(successor.control().state()));
}

TEST(ReplicaReplay, OutOfOrderOrRepeatedEntryIsRefused) {
  ReplicaLog primary = started();
  ReplicaLog backup = started();
  auto a = primary.submit(go("s", 1, 1), 1);
  auto b = primary.submit(go("s", 2, 2), 1);
  EXPECT_FALSE(backup.replay(b.logged[0]));
  ASSERT_TRUE(backup.replay(a.logged[0]));
  EXPECT_FALSE(backup.replay(a.logged[0]));
  EXPECT_EQ(primary.entries_after(0).size(), 2u);
  EXPECT_EQ(primary.entries_after(1).size(), 1u);
}

TEST(ReplicaSnapshot, RestoredReplicaContinuesExactlyLikeTheOriginal) {
  ReplicaLog a = started();
  (void)a.submit(go("s", 1, 1), 1);
  (void)a.submit(go("s", 2, 2), 1);
  auto b = ReplicaLog::restore(org(), a.snapshot());
  ASSERT_TRUE(b);
  EXPECT_EQ(b->submit(go("s", 2, 2), 2).what, Intake::kDuplicate);
  auto ra = a.submit(go("s", 3, 3), 2);
  auto rb = b->submit(go("s", 3, 3), 2);
  EXPECT_EQ(ra.logged[0].index, rb.logged[0].index);
  EXPECT_EQ(encode(a.control().state()), encode(b->control().state()));
}

// --- election -------------------------------------------------------------------------------
using What = ElectionDecision::What;

TEST(Election, BackupWaitsForTheGracePeriodBeforeTakingOver) {
  ReplicaView self{"b", 3, false, 10, 5, true};
  std::vector<ReplicaView> peers{{"a", 3, true, 10, 10, false}};
  EXPECT_EQ(decide(self, peers, false).what, What::kStay);
  auto d = decide(self, peers, true);
  EXPECT_EQ(d.what, What::kBecomePrimary);
  EXPECT_EQ(d.epoch, next_epoch(3, 5));
}

TEST(Election, EpochsOfOneTermDifferByStrengthAndRiseWithEachTerm) {
  EXPECT_EQ(next_epoch(0, 5), kEpochSlots + 5);
  EXPECT_EQ(next_epoch(0, 7), kEpochSlots + 7);
  EXPECT_GT(next_epoch(next_epoch(0, 7), 5), next_epoch(0, 7));
  EXPECT_GT(next_epoch(kEpochSlots + 900, 0), kEpochSlots + 900);
  EXPECT_EQ(next_epoch(0, -3), kEpochSlots);                    // clamped into the slots
  EXPECT_EQ(next_epoch(0, 100000), 2 * kEpochSlots - 1);
}

TEST(Election, TheBackupWithTheLongestLogTakesOver) {
  ReplicaView b{"b", 3, false, 10, 50, true};
  ReplicaView c{"c", 3, false, 12, 5, true};
  std::vector<ReplicaView> seen_by_b{{"a", 3, true, 12, 100, false}, c};
  std::vector<ReplicaView> seen_by_c{{"a", 3, true, 12, 100, false}, b};
  EXPECT_EQ(decide(b, seen_by_b, true).what, What::kStay);
  EXPECT_EQ(decide(b, seen_by_b, true).leader, "c");
  EXPECT_EQ(decide(c, seen_by_c, true).what, What::kBecomePrimary);
}

TEST(Election, AReplicaWaitingForASnapshotIsTheLastChoiceWhateverItsLog) {
  ReplicaView stale{"a", 3, false, 40, 30, true, /*needs_snapshot=*/true};  // longer, diverged log
  ReplicaView in_step{"b", 3, false, 12, 5, true};
  EXPECT_EQ(decide(stale, {in_step}, true).what, What::kStay);
  EXPECT_EQ(decide(in_step, {stale}, true).what, What::kBecomePrimary);
  EXPECT_EQ(decide(stale, {}, true).what, What::kBecomePrimary);  // alone, it is all there is
}

TEST(Election, BackupFollowsALivePrimary) {
  ReplicaView self{"b", 3, false, 10, 5, true};
  auto d = decide(self, {{"a", 3, true, 10, 10, true}}, true);
  EXPECT_EQ(d.what, What::kStay);
  EXPECT_EQ(d.leader, "a");
}

TEST(Election, OfTwoPrimariesAfterAPartitionTheLowerEpochStepsDown) {
  ReplicaView old_primary{"a", 3, true, 10, 10, true};
  ReplicaView new_primary{"b", 4, true, 15, 5, true};
  EXPECT_EQ(decide(old_primary, {new_primary}, true).what, What::kStepDown);
  EXPECT_EQ(decide(old_primary, {new_primary}, true).leader, "b");
  EXPECT_EQ(decide(new_primary, {old_primary}, true).what, What::kStay);
}

TEST(Election, EqualEpochsAreSettledByStrengthThenId) {
  ReplicaView a{"a", 4, true, 10, 10, true};
  ReplicaView b{"b", 4, true, 10, 5, true};
  EXPECT_EQ(decide(b, {a}, true).what, What::kStepDown);
  EXPECT_EQ(decide(a, {b}, true).what, What::kStay);
}

}  // namespace
}  // namespace cadre::reorg
