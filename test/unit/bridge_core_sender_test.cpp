// robot_bridge/core sender rules (cadre/bridge/sender.hpp): which acks a sender acts on (its
// source, the highest term, its incarnation, refusals) and the terms shared with assignments.
#include <gtest/gtest.h>

#include "cadre/bridge/sender.hpp"

namespace cadre::bridge {
namespace {

constexpr std::uint64_t kInc = 1'734'400'000'000;

AckView ack(std::uint64_t term, std::uint64_t incarnation, std::uint64_t watermark) {
  AckView v;
  v.source = "bridge/p1";
  v.term = term;
  v.incarnation = incarnation;
  v.watermark = watermark;
  return v;
}

TEST(AckGate, AnAckOfOurIncarnationMovesTheWatermark) {
  AckGate gate{"bridge/p1", kInc};
  const AckDecision d = gate.take(ack(3, kInc, 4));
  EXPECT_EQ(d.kind, AckDecision::kWatermark);
  EXPECT_EQ(d.watermark, 4u);
  EXPECT_EQ(gate.watermark(), 4u);
  EXPECT_EQ(gate.take(ack(3, kInc, 4)).kind, AckDecision::kIgnored) << "the same watermark adds nothing";
  EXPECT_EQ(gate.take(ack(3, kInc, 2)).kind, AckDecision::kIgnored) << "nor an older one";
  EXPECT_EQ(gate.watermark(), 4u);
}

TEST(AckGate, AnotherSendersAckIsIgnored) {
  AckGate gate{"bridge/p1", kInc};
  AckView other = ack(3, kInc, 4);
  other.source = "bridge/p10";
  EXPECT_EQ(gate.take(other).kind, AckDecision::kIgnored);
  other.min_incarnation = kInc + 5;
  EXPECT_EQ(gate.take(other).kind, AckDecision::kIgnored) << "nor is another sender's refusal ours";
  EXPECT_EQ(gate.watermark(), 0u);
}

TEST(AckGate, AnAckOfAnotherIncarnationIsIgnored) {
  AckGate gate{"bridge/p1", kInc};
  // A previous run's last ack (the ack topic keeps it for late joiners), and a newer run's.
  EXPECT_EQ(gate.take(ack(3, kInc - 1, 9)).kind, AckDecision::kIgnored);
  EXPECT_EQ(gate.take(ack(3, kInc + 1, 9)).kind, AckDecision::kIgnored);
  EXPECT_EQ(gate.watermark(), 0u);
}

TEST(AckGate, AnAckOfAnOlderTermIsIgnored) {
  AckGate gate{"bridge/p1", kInc};
  ASSERT_EQ(gate.take(ack(5, kInc, 2)).kind, AckDecision::kWatermark);
  const AckDecision late = gate.take(ack(4, kInc, 3));  // a deposed leader's, delivered late
  EXPECT_EQ(late.kind, AckDecision::kIgnored);
  EXPECT_EQ(gate.watermark(), 2u);
  EXPECT_EQ(gate.take(ack(5, kInc, 3)).kind, AckDecision::kWatermark) << "the same term is fine";
  EXPECT_EQ(gate.highest_term(), 5u);
}

TEST(AckGate, AssignmentsAndAcksShareTheHighestTerm) {
  AckGate gate{"bridge/p1", kInc};
  EXPECT_TRUE(gate.admit_term(7));  // an assignment of term 7
  EXPECT_EQ(gate.take(ack(6, kInc, 1)).kind, AckDecision::kIgnored);
  ASSERT_EQ(gate.take(ack(8, kInc, 1)).kind, AckDecision::kWatermark);
  EXPECT_FALSE(gate.admit_term(7)) << "an assignment of term 7 after an ack of term 8";
  EXPECT_TRUE(gate.admit_term(8));
}

TEST(AckGate, ARefusalOfOurIncarnationAsksForANewOneAboveEverythingItNames) {
  AckGate gate{"bridge/p1", kInc};
  AckView forgotten = ack(3, kInc, 0);  // the sender was forgotten: floor above us
  forgotten.min_incarnation = kInc + 100;
  forgotten.rejected_seq = 1;
  AckDecision d = gate.take(forgotten);
  EXPECT_EQ(d.kind, AckDecision::kRefused);
  EXPECT_EQ(d.renew_above, kInc + 100);

  AckView older = ack(3, kInc + 500, 12);  // a newer incarnation of our id is current
  older.min_incarnation = kInc + 499;      // "current - 1"
  d = gate.take(older);
  EXPECT_EQ(d.kind, AckDecision::kRefused);
  EXPECT_EQ(d.renew_above, kInc + 500) << "above the current incarnation, not only min_incarnation";

  AckView exact = ack(3, kInc, 0);
  exact.min_incarnation = kInc;  // every incarnation <= it is refused: ours too
  EXPECT_EQ(gate.take(exact).kind, AckDecision::kRefused);
  EXPECT_EQ(gate.watermark(), 0u);
}

TEST(AckGate, ARefusalOfAnOlderTermIsIgnored) {
  AckGate gate{"bridge/p1", kInc};
  ASSERT_TRUE(gate.admit_term(9));
  AckView refusal = ack(8, kInc, 0);
  refusal.min_incarnation = kInc + 1;
  EXPECT_EQ(gate.take(refusal).kind, AckDecision::kIgnored);
}

TEST(AckGate, AfterARenewalOnlyTheNewIncarnationCountsAndOldRefusalsAreStale) {
  AckGate gate{"bridge/p1", kInc};
  ASSERT_EQ(gate.take(ack(3, kInc, 5)).kind, AckDecision::kWatermark);
  gate.renew(kInc + 1000);
  EXPECT_EQ(gate.incarnation(), kInc + 1000);
  EXPECT_EQ(gate.watermark(), 0u);
  AckView stale = ack(3, kInc, 0);  // the refusal of the old incarnation, a second time
  stale.min_incarnation = kInc + 100;
  EXPECT_EQ(gate.take(stale).kind, AckDecision::kIgnored);
  EXPECT_EQ(gate.take(ack(3, kInc, 6)).kind, AckDecision::kIgnored) << "the old incarnation's watermark";
  const AckDecision d = gate.take(ack(3, kInc + 1000, 1));
  EXPECT_EQ(d.kind, AckDecision::kWatermark);
  EXPECT_EQ(d.watermark, 1u) << "the new incarnation's numbering starts again at 1";
}

TEST(AckGate, ARejectionIsReportedOnceAndNotWhenTheAckAlsoRefusedSomething) {
  AckGate gate{"bridge/p1", kInc};
  AckView a = ack(3, kInc, 3);
  a.rejected_seq = 2;
  a.reason = "unknown goal";
  AckDecision d = gate.take(a);
  ASSERT_EQ(d.kind, AckDecision::kWatermark);
  EXPECT_EQ(d.rejected_seq, 2u);
  EXPECT_EQ(d.reason, "unknown goal");
  a.watermark = 4;  // the same rejected_seq again (the last one in a later command)
  d = gate.take(a);
  ASSERT_EQ(d.kind, AckDecision::kWatermark);
  EXPECT_EQ(d.rejected_seq, 0u) << "already reported with watermark 3";

  AckView mixed = ack(3, kInc, 6);  // a command that also refused an input of an older incarnation
  mixed.rejected_seq = 6;
  mixed.min_incarnation = kInc - 1;
  d = gate.take(mixed);
  ASSERT_EQ(d.kind, AckDecision::kWatermark);
  EXPECT_EQ(d.rejected_seq, 0u) << "rejected_seq may be the refused input's";
}

}  // namespace
}  // namespace cadre::bridge
