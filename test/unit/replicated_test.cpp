// ReplicatedState (replicated.hpp): exactly-once intake by (sender, incarnation, seq), sender
// expiry and the expiry floor, max_senders, snapshots, digests and the command codec; and the
// bounded live state: GoalTree::forget's rules on small trees, a property test against an
// unpruned state on random organizations, and a long patrol cycle.
#include "cadre/reorg/replicated.hpp"

#include <algorithm>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cadre/reorg/codec.hpp"
#include "cadre/reorg/command_codec.hpp"
#include "cadre/reorg/config/loader.hpp"
#include "cadre/testing/models.hpp"

namespace cadre::reorg {
namespace {

using ::testing::HasSubstr;

// --- the IED organization and its inputs ----------------------------------------------------

Organization load_org(const std::string& relative) {
  auto o = config::load_organization(std::string{CADRE_SOURCE_DIR} + "/" + relative);
  if (!o) {
    ADD_FAILURE() << o.error().message;
    return Organization{};
  }
  return *o;
}

const Organization& ied() {
  static const Organization org = load_org("config/organizations/ied.yaml");
  return org;
}

std::vector<Agent> lab_team() {
  auto t = config::load_team(std::string{CADRE_SOURCE_DIR} + "/config/teams/lab.yaml", ied());
  if (!t) {
    ADD_FAILURE() << t.error().message;
    return {};
  }
  return t->agents;
}

ReplicatedState started(Retention r = {}) {
  auto s = ReplicatedState::start(ied(), lab_team(), r);
  if (!s) ADD_FAILURE() << s.error().message;
  CADRE_EXPECTS(s.has_value());
  return std::move(*s);
}

Polygon square(double side) { return {{0, 0}, {side, 0}, {side, side}, {0, side}}; }

// After start: 1 MonitorIEDs, 2 InteractWithUser; a monitor event makes MonitorArea 3 and its
// DivideArea 4; each patrol event from 4 then makes one PatrolArea.
constexpr GoalId kInteract{2};
constexpr GoalId kDivide{4};

Input monitor(double side) { return AppEvent{EventClassId{"monitor"}, {{"area", square(side)}}, kInteract}; }
Input patrol(const std::string& area_id, GoalId divide = kDivide) {
  return AppEvent{EventClassId{"patrol"}, {{"area_id", area_id}, {"area", square(1)}}, divide};
}
Envelope from(const std::string& source, std::uint64_t incarnation, std::uint64_t seq, Input in) {
  return Envelope{source, seq, std::move(in), incarnation};
}

// Applies `c` at the next log index; a failure is a test failure.
Applied step(ReplicatedState& s, std::uint64_t term, std::int64_t time_ms, std::vector<Envelope> inputs) {
  auto a = s.apply(Command{term, time_ms, std::move(inputs)}, s.applied_index() + 1);
  if (!a) {
    ADD_FAILURE() << a.error().message;
    return {};
  }
  return std::move(*a);
}

std::size_t goal_count(const ReplicatedState& s) { return s.control().goals().instances().size(); }

bool logged(const Applied& a, const std::string& what) {
  return std::any_of(a.log.begin(), a.log.end(), [&](const std::string& l) { return l.find(what) != std::string::npos; });
}

// --- exactly once -----------------------------------------------------------------------------

TEST(ReplicatedIntake, InOrderInputsAreAppliedInOneStepAndAcknowledgedWithTheirWatermark) {
  ReplicatedState s = started();
  const std::size_t before = goal_count(s);
  Applied a = step(s, 1, 1000, {from("bridge/laptop", 7, 1, monitor(10)), from("bridge/laptop", 7, 2, patrol("A"))});
  ASSERT_EQ(a.acks.size(), 1u);
  EXPECT_EQ(a.acks[0], (Ack{"bridge/laptop", 7, 2, 1, 0, "", 0}));
  EXPECT_TRUE(a.log.empty());
  EXPECT_EQ(goal_count(s), before + 3);  // MonitorArea, DivideArea, PatrolArea
  EXPECT_TRUE(a.report.reorganized);     // once, for both inputs
  const GoalId patrol_area{5};
  ASSERT_NE(s.control().goals().find(patrol_area), nullptr);
  EXPECT_EQ(s.control().goals().find(patrol_area)->state, GoalState::kActive);
  EXPECT_TRUE(std::any_of(a.report.added.begin(), a.report.added.end(),
                          [&](const Assignment& x) { return x.goal == patrol_area; }));
  EXPECT_EQ(s.sender("bridge/laptop"), (SenderRecord{7, 2, 1000}));
  EXPECT_EQ(s.applied_index(), 1u);
}

TEST(ReplicatedIntake, ADuplicateIsNotAppliedAgainAndIsAcknowledgedWithTheSameWatermark) {
  ReplicatedState s = started();
  (void)step(s, 1, 1000, {from("bridge/laptop", 7, 1, monitor(10))});
  const std::size_t before = goal_count(s);
  const StateDigests d = digests(s);
  Applied again = step(s, 1, 1001, {from("bridge/laptop", 7, 1, monitor(10))});
  ASSERT_EQ(again.acks.size(), 1u);
  EXPECT_EQ(again.acks[0], (Ack{"bridge/laptop", 7, 1, 1, 0, "", 0}));
  EXPECT_EQ(goal_count(s), before);
  EXPECT_FALSE(again.report.reorganized);  // nothing was applied, so nothing to reason about
  EXPECT_EQ(digests(s).state, d.state);
}

// A membership change's note (the leader made it outside the state) advances the sender's
// watermark, is logged, and changes nothing in the organization; a failed change's rejects it.
TEST(ReplicatedIntake, ANoteAdvancesTheWatermarkAndChangesNothingElse) {
  ReplicatedState s = started();
  const StateDigests before = digests(s);
  Envelope added = from("console/op", 3, 1, monitor(10));  // its input is ignored
  added.note = "replica r4: add done, members now r1:voter,r2:voter,r3:voter,r4:spare";
  Envelope failed = from("console/op", 3, 2, Reorganize{});
  failed.note = "replica r9: promote failed: no such server";
  failed.note_rejects = true;
  // Both survive the log's encoding.
  auto back = decode_command(encode_command(Command{1, 1000, {added, failed}}));
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->inputs.size(), 2u);
  EXPECT_EQ(back->inputs[0].note, added.note);
  EXPECT_FALSE(back->inputs[0].note_rejects);
  EXPECT_TRUE(back->inputs[1].note_rejects);
  Applied a = step(s, 1, 1000, back->inputs);
  ASSERT_EQ(a.acks.size(), 1u);
  EXPECT_EQ(a.acks[0].watermark, 2u);
  EXPECT_EQ(a.acks[0].rejected_seq, 2u);
  EXPECT_EQ(a.acks[0].reason, failed.note);
  EXPECT_TRUE(logged(a, "replica r4: add done"));
  EXPECT_EQ(digests(s).state, before.state);  // no MonitorArea: the note's input was not applied
  EXPECT_FALSE(a.report.reorganized);
  // A duplicate of the note is not applied again.
  Applied again = step(s, 1, 1001, {added});
  EXPECT_EQ(again.acks[0].watermark, 2u);
  EXPECT_FALSE(logged(again, "add done"));
  // note_rejects without a note is refused by the codec (and so is a note that is not a string);
  // in the JSON format of old journals here, in the binary one in command_codec_test.
  nlohmann::json j = nlohmann::json::parse(encode_command_json(Command{1, 1, {from("console/op", 3, 3, Reorganize{})}}));
  ASSERT_TRUE(decode_command(j.dump()));
  j["inputs"][0]["note_rejects"] = true;
  auto bad = decode_command(j.dump());
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("note_rejects"), std::string::npos) << bad.error().message;
  j["inputs"][0].erase("note_rejects");
  j["inputs"][0]["note"] = 7;
  EXPECT_FALSE(decode_command(j.dump()));
}

TEST(ReplicatedIntake, AGapIsNotAppliedIsLoggedAndLeavesTheWatermark) {
  ReplicatedState s = started();
  (void)step(s, 1, 1000, {from("bridge/laptop", 7, 1, monitor(10))});
  const std::size_t before = goal_count(s);
  Applied gap = step(s, 1, 1001, {from("bridge/laptop", 7, 3, patrol("C"))});
  ASSERT_EQ(gap.acks.size(), 1u);
  EXPECT_EQ(gap.acks[0], (Ack{"bridge/laptop", 7, 1, 1, 0, "", 0}));
  EXPECT_TRUE(logged(gap, "gap: input 3 (incarnation 7) of 'bridge/laptop' waits for 2"));
  EXPECT_EQ(goal_count(s), before);
  Applied filled = step(s, 1, 1002, {from("bridge/laptop", 7, 2, patrol("B")), from("bridge/laptop", 7, 3, patrol("C"))});
  EXPECT_EQ(filled.acks[0].watermark, 3u);
  EXPECT_EQ(goal_count(s), before + 2);
}

TEST(ReplicatedIntake, AnInputTheOrganizationRejectsAdvancesTheWatermarkWithItsReason) {
  ReplicatedState s = started();
  Applied a = step(s, 2, 1000, {from("console/op", 5, 1, AgentLost{AgentId{"ghost"}}), from("console/op", 5, 2, monitor(10))});
  ASSERT_EQ(a.acks.size(), 1u);
  EXPECT_EQ(a.acks[0].watermark, 2u);
  EXPECT_EQ(a.acks[0].rejected_seq, 1u);
  EXPECT_THAT(a.acks[0].reason, HasSubstr("unknown agent 'ghost'"));
  EXPECT_EQ(a.acks[0].min_incarnation, 0u);
  EXPECT_TRUE(logged(a, "rejected input 1 (incarnation 5) of 'console/op'"));
  EXPECT_NE(s.control().goals().find(GoalId{3}), nullptr);  // the input after it was applied
  // Resent, it is a duplicate now: never applied, never rejected again.
  Applied again = step(s, 2, 1001, {from("console/op", 5, 1, AgentLost{AgentId{"ghost"}})});
  EXPECT_EQ(again.acks[0], (Ack{"console/op", 5, 2, 2, 0, "", 0}));
  EXPECT_TRUE(again.log.empty());
}

TEST(ReplicatedIntake, AHigherIncarnationStartsAgainAtOneAndALowerOneIsRefused) {
  ReplicatedState s = started();
  (void)step(s, 1, 1000, {from("bridge/laptop", 100, 1, monitor(10)), from("bridge/laptop", 100, 2, monitor(20))});
  const std::size_t before = goal_count(s);
  Applied reset = step(s, 1, 1001, {from("bridge/laptop", 200, 1, monitor(30))});
  EXPECT_EQ(reset.acks[0], (Ack{"bridge/laptop", 200, 1, 1, 0, "", 0}));
  EXPECT_EQ(goal_count(s), before + 2);
  EXPECT_EQ(s.sender("bridge/laptop"), (SenderRecord{200, 1, 1001}));

  Applied old = step(s, 1, 1002, {from("bridge/laptop", 100, 3, monitor(40))});
  EXPECT_EQ(goal_count(s), before + 2);  // not applied
  ASSERT_EQ(old.acks.size(), 1u);
  EXPECT_EQ(old.acks[0].incarnation, 200u);
  EXPECT_EQ(old.acks[0].watermark, 1u);
  EXPECT_EQ(old.acks[0].rejected_seq, 3u);
  EXPECT_EQ(old.acks[0].min_incarnation, 199u);  // every incarnation <= 199 is refused
  EXPECT_THAT(old.acks[0].reason, HasSubstr("incarnation 100 is older than the current 200"));
  EXPECT_EQ(s.sender("bridge/laptop"), (SenderRecord{200, 1, 1001}));  // unchanged, not even seen
}

TEST(ReplicatedIntake, MalformedEnvelopesAreRefusedAlone) {
  ReplicatedState s = started();
  Applied a = step(s, 1, 1000,
                   {from("", 1, 1, monitor(10)), from("bridge/x", 1, 0, monitor(10)),
                    from(std::string(kMaxSourceLength + 1, 'x'), 1, 1, monitor(10)), from("bad\nid", 1, 1, monitor(10)),
                    from("bridge/ok", 1, 1, monitor(10))});
  ASSERT_EQ(a.acks.size(), 5u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(a.acks[i].rejected_seq, i == 1 ? 0u : 1u) << i;
    EXPECT_FALSE(a.acks[i].reason.empty()) << i;
  }
  EXPECT_THAT(a.acks[1].reason, HasSubstr("start at 1"));
  EXPECT_EQ(a.acks[4], (Ack{"bridge/ok", 1, 1, 1, 0, "", 0}));
  EXPECT_EQ(s.senders().size(), 1u);
}

// --- expiry, the floor, max_senders -----------------------------------------------------------

TEST(ReplicatedExpiry, AForgottenSendersReplayIsRefusedAndANewIncarnationAboveTheFloorIsAccepted) {
  Retention r;
  r.sender_expiry_ms = 1000;
  ReplicatedState s = started(r);
  (void)step(s, 1, 1000, {from("bridge/a", 500, 1, monitor(10))});
  Applied early = step(s, 1, 1999, {from("bridge/b", 1, 1, monitor(20))});
  EXPECT_TRUE(s.sender("bridge/a").has_value());  // unseen for 999 ms only
  EXPECT_FALSE(logged(early, "forgot"));
  EXPECT_EQ(s.expiry_floor(), 0u);

  Applied expired = step(s, 1, 2000, {from("bridge/b", 1, 2, monitor(30))});
  EXPECT_FALSE(s.sender("bridge/a").has_value());
  EXPECT_TRUE(s.sender("bridge/b").has_value());
  EXPECT_TRUE(logged(expired, "forgot sender 'bridge/a' (incarnation 500, watermark 1, last seen 1000)"));
  EXPECT_EQ(s.expiry_floor(), 2000u);

  const std::size_t before = goal_count(s);
  Applied replay = step(s, 1, 2001, {from("bridge/a", 500, 1, monitor(40))});
  EXPECT_EQ(goal_count(s), before);
  ASSERT_EQ(replay.acks.size(), 1u);
  EXPECT_EQ(replay.acks[0].min_incarnation, 2000u);
  EXPECT_EQ(replay.acks[0].rejected_seq, 1u);
  EXPECT_EQ(replay.acks[0].watermark, 0u);
  EXPECT_THAT(replay.acks[0].reason, HasSubstr("expiry floor 2000"));
  EXPECT_FALSE(s.sender("bridge/a").has_value());

  Applied at_floor = step(s, 1, 2002, {from("bridge/a", 2000, 1, monitor(40))});
  EXPECT_EQ(at_floor.acks[0].min_incarnation, 2000u);
  EXPECT_EQ(goal_count(s), before);
  Applied fresh = step(s, 1, 2003, {from("bridge/a", 2001, 1, monitor(40))});
  EXPECT_EQ(fresh.acks[0], (Ack{"bridge/a", 2001, 1, 1, 0, "", 0}));
  EXPECT_EQ(goal_count(s), before + 2);
  // A known sender is not concerned by the floor: b's incarnation 1 is far below it.
  Applied b = step(s, 1, 2004, {from("bridge/b", 1, 3, monitor(50))});
  EXPECT_EQ(b.acks[0], (Ack{"bridge/b", 1, 3, 1, 0, "", 0}));
}

TEST(ReplicatedExpiry, TheFloorCoversAForgottenIncarnationAheadOfTheLeadersClock) {
  Retention r;
  r.sender_expiry_ms = 1000;
  ReplicatedState s = started(r);
  const std::uint64_t ahead = 9'000'000'000'000;
  (void)step(s, 1, 1000, {from("bridge/fast-clock", ahead, 1, monitor(10))});
  (void)step(s, 1, 5000, {});
  EXPECT_EQ(s.expiry_floor(), ahead);
  Applied replay = step(s, 1, 5001, {from("bridge/fast-clock", ahead, 1, monitor(10))});
  EXPECT_EQ(replay.acks[0].min_incarnation, ahead);
}

TEST(ReplicatedExpiry, BeyondMaxSendersTheLeastRecentlySeenIsForgotten) {
  Retention r;
  r.max_senders = 2;
  ReplicatedState s = started(r);
  (void)step(s, 1, 10, {from("bridge/a", 1, 1, monitor(10))});
  (void)step(s, 1, 20, {from("bridge/b", 1, 1, monitor(20))});
  (void)step(s, 1, 25, {from("bridge/a", 1, 2, monitor(25))});  // a is now seen after b
  Applied third = step(s, 1, 30, {from("bridge/c", 1, 1, monitor(30))});
  EXPECT_TRUE(logged(third, "forgot sender 'bridge/b'"));
  EXPECT_EQ(s.senders().size(), 2u);
  EXPECT_TRUE(s.sender("bridge/a").has_value());
  EXPECT_TRUE(s.sender("bridge/c").has_value());
  EXPECT_EQ(s.expiry_floor(), 30u);
  Applied replay = step(s, 1, 31, {from("bridge/b", 1, 2, monitor(40))});
  EXPECT_EQ(replay.acks[0].min_incarnation, 30u);
  EXPECT_FALSE(s.sender("bridge/b").has_value());
}

TEST(ReplicatedExpiry, TheCurrentLeadersOwnSourceOutlivesTheExpiryAndAnOldLeadersIsFenced) {
  Retention r;
  r.sender_expiry_ms = 1000;
  ReplicatedState s = started(r);
  (void)step(s, 3, 1000, {from("reorgd/r1", 3, 1, monitor(10)), from("bridge/x", 1, 1, monitor(11))});
  // Quiet for 4 s in its own term: still known, its numbering goes on. bridge/x is forgotten.
  Applied quiet = step(s, 3, 5000, {from("reorgd/r1", 3, 2, monitor(20))});
  EXPECT_EQ(quiet.acks[0], (Ack{"reorgd/r1", 3, 2, 3, 0, "", 0}));
  EXPECT_TRUE(logged(quiet, "forgot sender 'bridge/x'"));
  EXPECT_FALSE(logged(quiet, "reorgd/r1"));
  EXPECT_EQ(s.expiry_floor(), 5000u);
  // A new leader (term 4): its source starts at 1 although 4 is far below the (time) floor;
  // r1's record, of an older term, expires once unseen long enough.
  Applied next = step(s, 4, 9000, {from("reorgd/r2", 4, 1, monitor(30))});
  EXPECT_EQ(next.acks[0], (Ack{"reorgd/r2", 4, 1, 4, 0, "", 0}));
  EXPECT_TRUE(logged(next, "forgot sender 'reorgd/r1'"));
  // An old leader's input, replayed once its record is gone: refused, below the term.
  const std::size_t before = goal_count(s);
  Applied old = step(s, 4, 9001, {from("reorgd/r1", 3, 3, monitor(40))});
  EXPECT_EQ(goal_count(s), before);
  EXPECT_EQ(old.acks[0].rejected_seq, 3u);
  EXPECT_EQ(old.acks[0].min_incarnation, 3u);
  // r1 leading again in term 5: a new incarnation, from 1.
  Applied again = step(s, 5, 9002, {from("reorgd/r1", 5, 1, monitor(50))});
  EXPECT_EQ(again.acks[0], (Ack{"reorgd/r1", 5, 1, 5, 0, "", 0}));
}

// --- the log index ----------------------------------------------------------------------------

TEST(ReplicatedApply, ACommandAtAnIndexThatDoesNotIncreaseFailsAndChangesNothing) {
  ReplicatedState s = started();
  ASSERT_TRUE(s.apply(Command{1, 1000, {from("bridge/laptop", 1, 1, monitor(10))}}, 5));
  EXPECT_EQ(s.applied_index(), 5u);
  const StateDigests d = digests(s);
  for (std::uint64_t index : {5u, 4u, 0u}) {
    auto again = s.apply(Command{1, 2000, {from("bridge/laptop", 1, 2, monitor(20))}}, index);
    ASSERT_FALSE(again) << index;
    EXPECT_EQ(again.error().code, ErrorCode::kConflict);
    EXPECT_THAT(again.error().message, HasSubstr("does not follow the applied index 5"));
  }
  EXPECT_EQ(digests(s), d);
  EXPECT_TRUE(s.apply(Command{1, 2000, {from("bridge/laptop", 1, 2, monitor(20))}}, 9));  // gaps in the index are fine
}

TEST(ReplicatedApply, StartAndRestoreRefuseARetentionThatCannotWork) {
  for (Retention r : {Retention{.final_age_ms = -1}, Retention{.sender_expiry_ms = 0}, Retention{.max_senders = 0}}) {
    auto s = ReplicatedState::start(ied(), lab_team(), r);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, ErrorCode::kInvalidInput);
    EXPECT_THAT(s.error().message, HasSubstr("retention"));
    EXPECT_FALSE(ReplicatedState::restore(ied(), started().snapshot(), r));
  }
}

// --- digests and snapshots --------------------------------------------------------------------

// A mixed history for the IED team: events, achievements, duplicates, gaps, an old incarnation,
// a rejected input and a lost agent, from three senders, with time going on.
std::vector<Command> mixed_history(int commands) {
  std::vector<Command> out;
  std::mt19937_64 rng{42};
  std::uint64_t laptop = 0, patroller = 0;
  std::uint64_t next_goal = 5;  // after the first monitor
  out.push_back({1, 1000, {from("bridge/laptop", 1, ++laptop, monitor(10))}});
  for (int i = 0; i < commands; ++i) {
    Command c{1 + static_cast<std::uint64_t>(i / 50), 1001 + i * 100, {}};
    const auto k = rng() % 6;
    if (k <= 2) {
      c.inputs.push_back(from("bridge/laptop", 1, ++laptop, patrol("area" + std::to_string(i))));
      ++next_goal;
    } else if (k == 3 && next_goal > 5) {
      c.inputs.push_back(from("bridge/patroller-1", 1, ++patroller, GoalAchieved{GoalId{next_goal - 1}}));
    } else if (k == 4) {
      c.inputs.push_back(from("bridge/laptop", 1, laptop, patrol("dup")));  // a duplicate
      c.inputs.push_back(from("bridge/patroller-1", 0, 1, GoalAchieved{GoalId{3}}));  // old incarnation
      c.inputs.push_back(from("console/op", 1, 9, Reorganize{}));                    // a gap
    } else {
      c.inputs.push_back(from("console/op", 2, 1 + static_cast<std::uint64_t>(i), GoalFailed{GoalId{999}}));
    }
    if (i == commands / 2) c.inputs.push_back(from("reorgd/r1", c.term, 1, AgentLost{AgentId{"patroller-2"}}));
    out.push_back(std::move(c));
  }
  return out;
}

::testing::AssertionResult same_applied(const Applied& a, const Applied& b) {
  if (a.acks != b.acks) return ::testing::AssertionFailure() << "acks differ";
  if (a.log != b.log) return ::testing::AssertionFailure() << "logs differ";
  if (a.archived.size() != b.archived.size()) return ::testing::AssertionFailure() << "archived differ";
  for (std::size_t i = 0; i < a.archived.size(); ++i) {
    if (encode(a.archived[i]) != encode(b.archived[i])) return ::testing::AssertionFailure() << "archived " << i;
  }
  if (a.report.added != b.report.added || a.report.withdrawn != b.report.withdrawn ||
      a.report.goals.changed != b.report.goals.changed || a.report.reorganized != b.report.reorganized) {
    return ::testing::AssertionFailure() << "reports differ";
  }
  return ::testing::AssertionSuccess();
}

TEST(ReplicatedDigests, TwoStatesFedTheSameCommandsHaveEqualDigestsAfterEach) {
  Retention r;
  r.final_goals = 3;
  r.sender_expiry_ms = 5000;
  ReplicatedState a = started(r);
  ReplicatedState b = started(r);
  ReplicatedState other = started(r);
  EXPECT_EQ(digests(a), digests(b));
  (void)step(other, 1, 1, {from("bridge/x", 1, 1, monitor(99))});
  EXPECT_NE(digests(a).state, digests(other).state);
  EXPECT_NE(digests(a).senders, digests(other).senders);
  for (const Command& c : mixed_history(300)) {
    auto x = a.apply(c, a.applied_index() + 1);
    auto y = b.apply(c, b.applied_index() + 1);
    ASSERT_TRUE(x && y);
    ASSERT_TRUE(same_applied(*x, *y));
    ASSERT_EQ(digests(a), digests(b));
    EXPECT_NE(digests(a).state, 0u);
  }
  EXPECT_GT(a.senders().size(), 1u);
}

// --- objects: one object per physical thing (the organization's `objects:`) ----------------

Input identify(const std::string& object, double x, double y, GoalId patrol_goal = GoalId{5}) {
  return AppEvent{EventClassId{"identify"}, {{"object", object}, {"position", Point{x, y}}}, patrol_goal};
}
// IdentifyObject goals in the tree, with their object parameter.
std::vector<std::string> identify_goals(const ReplicatedState& s) {
  std::vector<std::string> out;
  for (const auto& [id, g] : s.control().goals().instances()) {
    if (g.cls != GoalClassId{"IdentifyObject"}) continue;
    auto it = g.params.find("object");
    out.push_back(it != g.params.end() && std::holds_alternative<std::string>(it->second)
                      ? std::get<std::string>(it->second)
                      : std::string{"?"});
  }
  return out;
}

// A patrol area (goal 5) to report objects from, as a patroller does.
ReplicatedState with_patrol_area() {
  ReplicatedState s = started();
  step(s, 1, 1000, {from("bridge/laptop", 1, 1, monitor(20)), from("bridge/laptop", 1, 2, patrol("P1"))});
  const GoalInstance* g = s.control().goals().find(GoalId{5});
  EXPECT_TRUE(g != nullptr && g->cls == GoalClassId{"PatrolArea"});
  return s;
}

TEST(ReplicatedObjects, ReportsOfOneThingFromSeveralRobotsMakeOneObjectAndOneIdentifyGoal) {
  ReplicatedState s = with_patrol_area();
  // Three reports of one thing, 1.5 to 2.5 m apart, by two robots with their own numbering.
  const Applied a = step(s, 1, 2000,
                         {from("bridge/patroller-1", 1, 1, identify("patroller-1.608957-1", 4.0, 6.0)),
                          from("bridge/patroller-2", 1, 1, identify("patroller-2.1-1", 5.5, 6.0)),
                          from("bridge/patroller-1", 1, 2, identify("patroller-1.608957-2", 4.0, 8.5))});
  EXPECT_EQ(identify_goals(s), std::vector<std::string>{"object-1"});
  ASSERT_EQ(s.objects().objects().size(), 1u);
  const TrackedObject& o = s.objects().objects().begin()->second;
  EXPECT_EQ(o.id, "object-1");
  EXPECT_EQ(o.reports, 3u);
  EXPECT_EQ(o.first_reporter, "bridge/patroller-1");
  EXPECT_GT(o.position.x, 4.0);  // the estimate moved towards the later reports
  EXPECT_GT(o.position.y, 6.0);
  EXPECT_EQ(s.objects().merged(), 2u);
  EXPECT_TRUE(logged(a, "is object-1")) << "a merged report is logged";
  for (const Ack& ack : a.acks) EXPECT_EQ(ack.rejected_seq, 0u) << ack.source << " " << ack.reason;
}

TEST(ReplicatedObjects, ObjectsFartherApartThanTheGateAreDistinctWithIdsThatNeverRepeat) {
  ReplicatedState s = with_patrol_area();
  // The same reporter id for two things (a role instance numbering from 1 again), 6 m apart.
  step(s, 1, 2000,
       {from("bridge/patroller-1", 1, 1, identify("p-1", 4.0, 6.0)), from("bridge/patroller-3", 1, 1, identify("p-1", 10.0, 6.0))});
  EXPECT_EQ(identify_goals(s), (std::vector<std::string>{"object-1", "object-2"}));
  // A robot restarted with a new incarnation reports the first one again: still object-1.
  step(s, 1, 3000, {from("bridge/patroller-1", 2, 1, identify("p-1", 4.5, 5.5))});
  EXPECT_EQ(identify_goals(s).size(), 2u);
  EXPECT_EQ(s.objects().objects().size(), 2u);
}

TEST(ReplicatedObjects, AnIdentifiedObjectIsNeverRaisedAgain) {
  ReplicatedState s = with_patrol_area();
  step(s, 1, 2000, {from("bridge/patroller-1", 1, 1, identify("x", 4.0, 6.0))});
  GoalId identify_goal{0};
  for (const auto& [id, g] : s.control().goals().instances()) {
    if (g.cls == GoalClassId{"MachineIdentification"}) identify_goal = id;
  }
  ASSERT_NE(identify_goal.value, 0u);
  step(s, 1, 3000, {from("bridge/patroller-2", 1, 1, GoalAchieved{identify_goal})});  // inert, by machine
  const std::size_t goals_before = goal_count(s);
  step(s, 1, 4000, {from("bridge/patroller-2", 1, 2, identify("y", 4.2, 6.3))});
  EXPECT_EQ(goal_count(s), goals_before) << "a report of the identified object made goals";
  EXPECT_EQ(s.objects().objects().begin()->second.reports, 2u);
}

TEST(ReplicatedObjects, AReportWithoutAPositionIsRejectedAloneAndTheTableSurvivesASnapshot) {
  ReplicatedState s = with_patrol_area();
  const Applied a = step(
      s, 1, 2000,
      {from("bridge/patroller-1", 1, 1, AppEvent{EventClassId{"identify"}, {{"object", std::string{"x"}}}, GoalId{5}}),
       from("bridge/patroller-1", 1, 2, identify("x", 4.0, 6.0)), from("bridge/patroller-2", 1, 1, identify("z", 20.0, 6.0))});
  ASSERT_FALSE(a.acks.empty());
  bool rejected = false;
  for (const Ack& ack : a.acks) rejected = rejected || (ack.source == "bridge/patroller-1" && ack.rejected_seq == 1);
  EXPECT_TRUE(rejected) << "the report without a position was not rejected";
  EXPECT_EQ(identify_goals(s), (std::vector<std::string>{"object-1", "object-2"}));
  auto b = ReplicatedState::restore(ied(), s.snapshot());
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_EQ(digests(*b), digests(s));
  ASSERT_EQ(b->objects().objects().size(), 2u);
  // Both go on alike: a report near object-2 merges on each.
  auto x = s.apply(Command{1, 5000, {from("bridge/patroller-3", 1, 1, identify("q", 19.0, 6.5))}}, s.applied_index() + 1);
  auto y = b->apply(Command{1, 5000, {from("bridge/patroller-3", 1, 1, identify("q", 19.0, 6.5))}}, b->applied_index() + 1);
  ASSERT_TRUE(x && y);
  EXPECT_EQ(digests(*b), digests(s));
  EXPECT_EQ(b->objects().merged(), 1u);
  // A snapshot's table is checked.
  std::string bad = s.snapshot();
  const auto at = bad.find("\"next\":");
  ASSERT_NE(at, std::string::npos);
  bad.replace(at, 7, "\"next\":0,\"was\":");
  EXPECT_FALSE(ReplicatedState::restore(ied(), bad));
}

TEST(ReplicatedObjects, AnEventAboutAKnownObjectCarriesTheTablesRefinedPosition) {
  ReplicatedState s = with_patrol_area();
  step(s, 1, 2000,
       {from("bridge/patroller-1", 1, 1, identify("a", 1.0, 5.0)), from("bridge/patroller-1", 1, 2, identify("b", 2.5, 4.6))});
  const Point table = s.objects().objects().begin()->second.position;
  GoalId machine{0};
  for (const auto& [id, g] : s.control().goals().instances()) {
    if (g.cls == GoalClassId{"MachineIdentification"}) machine = id;
  }
  ASSERT_NE(machine.value, 0u);
  // The identifier raises defuse with its goal's (first report's) position: the DefuseIED goal
  // gets the table's estimate instead.
  step(s, 1, 3000,
       {from("bridge/identifier-1", 1, 1,
             AppEvent{EventClassId{"defuse"}, {{"object", std::string{"object-1"}}, {"position", Point{1.0, 5.0}}}, machine})});
  const GoalInstance* defuse = nullptr;
  for (const auto& [id, g] : s.control().goals().instances()) {
    if (g.cls == GoalClassId{"DefuseIED"}) defuse = &g;
  }
  ASSERT_NE(defuse, nullptr);
  const auto& p = std::get<Point>(defuse->params.at("position"));
  EXPECT_DOUBLE_EQ(p.x, table.x);
  EXPECT_DOUBLE_EQ(p.y, table.y);
  EXPECT_GT(p.x, 1.0);  // moved towards the second report
  // An event naming no table object goes on as it is.
  EXPECT_FALSE(s.objects().refined(AppEvent{EventClassId{"defuse"}, {{"object", std::string{"x-1"}}, {"position", Point{1, 1}}}, machine}));
  EXPECT_FALSE(s.objects().refined(AppEvent{EventClassId{"defuse"}, {{"object", std::string{"object-99"}}, {"position", Point{1, 1}}}, machine}));
  EXPECT_FALSE(s.objects().refined(AppEvent{EventClassId{"defuse"}, {{"object", std::string{"object-1x"}}, {"position", Point{1, 1}}}, machine}));
}

TEST(ReplicatedSnapshot, ARestoredStateHasEqualDigestsAndBehavesIdentically) {
  Retention r;
  r.final_goals = 2;
  r.sender_expiry_ms = 3000;
  const std::vector<Command> history = mixed_history(400);
  ReplicatedState a = started(r);
  std::size_t archived = 0;
  for (std::size_t i = 0; i < 200; ++i) archived += step(a, history[i].term, history[i].time_ms, history[i].inputs).archived.size();
  ASSERT_GT(archived, 0u);          // the snapshot is of a pruned tree
  ASSERT_GT(a.expiry_floor(), 0u);  // and of a state that forgot a sender
  ASSERT_GT(a.retained_finals(), 0u);
  const std::string bytes = a.snapshot();
  auto b = ReplicatedState::restore(ied(), bytes, r);
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_EQ(digests(*b), digests(a));
  EXPECT_EQ(b->snapshot(), bytes);
  EXPECT_EQ(b->applied_index(), a.applied_index());
  EXPECT_EQ(b->retained(), a.retained());
  for (std::size_t i = 200; i < history.size(); ++i) {
    auto x = a.apply(history[i], a.applied_index() + 1);
    auto y = b->apply(history[i], b->applied_index() + 1);
    ASSERT_TRUE(x && y);
    ASSERT_TRUE(same_applied(*x, *y)) << i;
    ASSERT_EQ(digests(a), digests(*b)) << i;
  }
}

TEST(ReplicatedSnapshot, ABadSnapshotIsRefusedWithItsReason) {
  const std::string good = started().snapshot();
  struct Case {
    std::string bytes;
    std::string says;
  };
  auto edit = [&](const std::string& from_text, const std::string& to_text) {
    std::string s = good;
    const auto at = s.find(from_text);
    CADRE_EXPECTS(at != std::string::npos);
    return s.replace(at, from_text.size(), to_text);
  };
  const std::vector<Case> cases{
      {"", "not JSON"},
      {"[]", "expected an object"},
      {edit("\"format\":\"cadre.replicated.1\"", "\"format\":\"cadre.replicated.0\""), "'format' must be"},
      {edit("\"finals\":[]", "\"finals\":[[1,0]]"), "not a final goal"},
      {edit("\"senders\":[]", "\"senders\":[{\"source\":\"\",\"incarnation\":1,\"watermark\":0,\"last_seen_ms\":0}]"),
       "must be a sender id"},
      {edit("\"clock_ms\":0", "\"clock_ms\":-5"), "'clock_ms' must be >= 0"},
  };
  for (const auto& c : cases) {
    auto r = ReplicatedState::restore(ied(), c.bytes);
    ASSERT_FALSE(r) << c.bytes;
    EXPECT_THAT(r.error().message, HasSubstr(c.says)) << c.bytes;
  }
}

// --- the command codec ------------------------------------------------------------------------

TEST(ReplicatedCodec, ACommandSurvivesEncodingExactly) {
  Command c{7, -12, {}};
  c.inputs.push_back(from("bridge/patroller-1", 1734400000000, 3, patrol("A")));
  c.inputs.push_back(from("console/op", 0, 1, PossessesChanged{AgentId{"p1"}, CapabilityId{"Movement"}, 0.1}));
  c.inputs.push_back(from("reorgd/r1", 7, 2, AgentJoined{lab_team().front()}));
  c.inputs.push_back(from("bridge/\xc3\xa9t\xc3\xa9", std::numeric_limits<std::uint64_t>::max(), 1, Reorganize{ReorgMode::kPartial}));
  const std::string bytes = encode_command(c);
  auto back = decode_command(bytes);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->term, 7u);
  EXPECT_EQ(back->time_ms, -12);
  ASSERT_EQ(back->inputs.size(), c.inputs.size());
  for (std::size_t i = 0; i < c.inputs.size(); ++i) {
    EXPECT_EQ(back->inputs[i].source, c.inputs[i].source);
    EXPECT_EQ(back->inputs[i].incarnation, c.inputs[i].incarnation);
    EXPECT_EQ(back->inputs[i].seq, c.inputs[i].seq);
    EXPECT_EQ(encode(back->inputs[i].input), encode(c.inputs[i].input));
  }
  EXPECT_EQ(encode_command(*back), bytes);
  auto empty = decode_command(encode_command(Command{}));
  ASSERT_TRUE(empty);
  EXPECT_TRUE(empty->inputs.empty());
}

TEST(ReplicatedCodec, MalformedCommandsGiveClearErrorsAndNeverThrow) {
  const std::string ok_input = R"({"kind":"reorganize","mode":"full"})";
  auto one = [&](const std::string& envelope) {
    return R"({"term":1,"time_ms":0,"inputs":[)" + envelope + "]}";
  };
  auto envelope = [&](const std::string& source, const std::string& seq, const std::string& input) {
    return R"({"source":)" + source + R"(,"incarnation":1,"seq":)" + seq + R"(,"input":)" + input + "}";
  };
  struct Case {
    std::string bytes;
    std::string says;
  };
  const std::vector<Case> cases{
      {"", "command: not JSON"},
      {"{\"term\":1,", "command: not JSON"},
      {"[1,2]", "command: expected an object"},
      {R"({"term":1,"time_ms":0})", "missing key 'inputs'"},
      {R"({"term":-1,"time_ms":0,"inputs":[]})", "'term' must be a non-negative integer"},
      {R"({"term":1.5,"time_ms":0,"inputs":[]})", "'term' must be a non-negative integer"},
      {R"({"term":1,"time_ms":"now","inputs":[]})", "'time_ms' must be an integer"},
      {R"({"term":1,"time_ms":18446744073709551615,"inputs":[]})", "'time_ms' is out of range"},
      {R"({"term":1,"time_ms":0,"inputs":{}})", "'inputs' must be a list"},
      {R"({"term":1,"time_ms":0,"inputs":[],"extra":1})", "unknown key 'extra'"},
      {one("7"), "inputs[0]: expected an object"},
      {one(envelope(R"("")", "1", ok_input)), "inputs[0]: 'source' must have 1 to 256 bytes and no control characters"},
      {one(envelope(R"("a\u0001b")", "1", ok_input)), "'source' must have 1 to 256 bytes"},
      {one(envelope("\"" + std::string(257, 's') + "\"", "1", ok_input)), "(257 bytes)"},
      {one(envelope("3", "1", ok_input)), "'source' must be a string"},
      {one(envelope(R"("s")", "0", ok_input)), "inputs[0]: 'seq' starts at 1"},
      {one(envelope(R"("s")", "\"1\"", ok_input)), "'seq' must be a non-negative integer"},
      {one(envelope(R"("s")", "1", R"({"kind":"explode"})")), "inputs[0].input: unknown input kind 'explode'"},
      {one(envelope(R"("s")", "1", R"({"kind":"achieved","goal":-3})")), "inputs[0].input: 'goal' must be"},
      {one(R"({"source":"s","incarnation":1,"seq":1})"), "inputs[0]: missing key 'input'"},
      {one(R"({"source":"s","incarnation":1,"seq":1,"input":{},"x":0})"), "inputs[0]: unknown key 'x'"},
      {"{\"term\":1,\"time_ms\":0,\"inputs\":[{\"source\":\"\xff\xfe\"}]}", "not JSON"},  // not UTF-8
  };
  for (const auto& c : cases) {
    auto r = decode_command(c.bytes);
    ASSERT_FALSE(r) << c.bytes;
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput) << c.bytes;
    EXPECT_THAT(r.error().message, HasSubstr(c.says)) << c.bytes;
  }
}

TEST(ReplicatedCodec, OversizedCommandsAreRefusedAsTooLarge) {
  auto too_long = decode_command(std::string(kMaxCommandBytes + 1, ' '));
  ASSERT_FALSE(too_long);
  EXPECT_EQ(too_long.error().code, ErrorCode::kTooLarge);
  EXPECT_THAT(too_long.error().message, HasSubstr("bytes, more than"));

  auto deep = decode_command(std::string(kMaxCommandDepth + 1, '[') + std::string(kMaxCommandDepth + 1, ']'));
  ASSERT_FALSE(deep);
  EXPECT_EQ(deep.error().code, ErrorCode::kTooLarge);
  EXPECT_THAT(deep.error().message, HasSubstr("nest deeper than 32"));
  // Brackets inside strings do not count.
  Command brackets{1, 0, {from("bridge/[[[[", 1, 1, patrol(std::string(100, '[')))}};
  EXPECT_TRUE(decode_command(encode_command(brackets)));

  Command many{1, 0, {}};
  for (std::size_t i = 0; i <= kMaxInputsPerCommand; ++i) many.inputs.push_back(from("s", 1, i + 1, Reorganize{}));
  auto too_many = decode_command(encode_command(many));
  ASSERT_FALSE(too_many);
  EXPECT_EQ(too_many.error().code, ErrorCode::kTooLarge);
  EXPECT_THAT(too_many.error().message, HasSubstr("65537 inputs, more than 65536"));
  many.inputs.pop_back();
  auto just = decode_command(encode_command(many));
  ASSERT_TRUE(just) << just.error().message;
  EXPECT_EQ(just->inputs.size(), kMaxInputsPerCommand);
}

// --- GoalTree::forget: the rules on small trees ----------------------------------------------

// Root = AND(Watch, Job(n), Stage(n)); Watch raises job(n) (a Job under the root), cancel(n)
// (removes matching Jobs) and stage(n); Stage = OR(Extra, First, Then), Extra created with it
// raises first(n) and then(n); First precedes Then within a Stage.
GoalModel jobs_model() {
  return testing::ModelBuilder{"Root"}
      .goal("Root", Decomposition::kAnd, {"Watch", "Job", "Stage"})
      .leaf("Watch")
      .leaf("Job", {{"n", ParamType::kInt}})
      .goal("Stage", Decomposition::kOr, {"Extra", "First", "Then"}, {{"n", ParamType::kInt}})
      .leaf("Extra", {{"n", ParamType::kInt}})
      .leaf("First", {{"n", ParamType::kInt}})
      .leaf("Then", {{"n", ParamType::kInt}})
      .event("job", {{"n", ParamType::kInt}})
      .event("cancel", {{"n", ParamType::kInt}})
      .event("stage", {{"n", ParamType::kInt}})
      .event("first", {{"n", ParamType::kInt}})
      .event("then", {{"n", ParamType::kInt}})
      .trigger("Watch", "Job", "job")
      .trigger("Watch", "Job", "cancel", /*negative=*/true)
      .trigger("Watch", "Stage", "stage")
      .trigger("Extra", "First", "first")
      .trigger("Extra", "Then", "then")
      .precedes("First", "Then")
      .build();
}

class Forget : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(has_errors(validate(model_)));
    ASSERT_TRUE(tree_.initial_trigger());
  }
  GoalId raise(const std::string& event, std::int64_t n, GoalId pursued = GoalId{2}) {
    auto r = tree_.occurred(AppEvent{EventClassId{event}, {{"n", n}}, pursued});
    EXPECT_TRUE(r) << r.error().message;
    return r && !r->created.empty() ? r->created.front() : GoalId{};
  }
  GoalModel model_ = jobs_model();
  GoalTree tree_{model_};
};

TEST_F(Forget, ALiveParentKeepsOneFinalChildPerStateAndTheRestCanGo) {
  const GoalId a = raise("job", 1);
  const GoalId b = raise("job", 2);
  ASSERT_TRUE(tree_.achieved(a));
  EXPECT_FALSE(tree_.forgettable(a));  // the root's only Achieved child: "one is Achieved" reads it
  EXPECT_TRUE(tree_.forget(a).empty());
  EXPECT_FALSE(tree_.forgettable(b));  // live
  ASSERT_TRUE(tree_.achieved(b));
  EXPECT_TRUE(tree_.forgettable(a));
  EXPECT_TRUE(tree_.forgettable(b));
  const std::vector<GoalInstance> gone = tree_.forget(a);
  ASSERT_EQ(gone.size(), 1u);
  EXPECT_EQ(gone[0].id, a);
  EXPECT_EQ(gone[0].state, GoalState::kAchieved);
  EXPECT_FALSE(tree_.forgettable(b));  // now the only one again
  EXPECT_TRUE(tree_.forgotten(a));
  EXPECT_FALSE(tree_.forgotten(b));
  EXPECT_FALSE(tree_.forgotten(GoalId{999}));  // never issued
  const auto& root_children = tree_.find(GoalId{1})->children;
  EXPECT_EQ(std::count(root_children.begin(), root_children.end(), a), 0);
  EXPECT_EQ(tree_.in_state(GoalState::kAchieved), std::vector<GoalId>{b});
  // Operations on the forgotten instance fail as on a final one.
  auto again = tree_.achieved(a);
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, ErrorCode::kConflict);
  EXPECT_THAT(again.error().message, HasSubstr("forgotten"));
  auto pursued = tree_.occurred(AppEvent{EventClassId{"job"}, {{"n", std::int64_t{5}}}, a});
  ASSERT_FALSE(pursued);
  EXPECT_EQ(pursued.error().code, ErrorCode::kConflict);
  auto unknown = tree_.achieved(GoalId{999});
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().code, ErrorCode::kNotFound);
}

TEST_F(Forget, RemovedChildrenAndChildrenOfAFinalParentCanAlwaysGo) {
  const GoalId a = raise("job", 1);
  ASSERT_TRUE(raise("cancel", 1).value == 0);  // creates nothing, removes a
  EXPECT_EQ(tree_.find(a)->state, GoalState::kRemoved);
  EXPECT_TRUE(tree_.forgettable(a));
  EXPECT_FALSE(tree_.forgettable(GoalId{1}));  // live
  // The organization ends: Watch fails, so the root fails and obviates the rest.
  const GoalId job = raise("job", 2);
  ASSERT_TRUE(tree_.failed(GoalId{2}));
  ASSERT_TRUE(is_final(tree_.find(GoalId{1})->state));
  EXPECT_TRUE(tree_.forgettable(job));
  EXPECT_FALSE(tree_.forgettable(GoalId{1}));  // its children first
  const std::vector<GoalInstance> gone = tree_.forget(GoalId{1});
  EXPECT_EQ(gone.size(), 4u);  // root, Watch, the removed and the obviated Job
  EXPECT_TRUE(tree_.instances().empty());
  // A tree whose every instance left still knows it has started and which ids it issued.
  auto restored = GoalTree::restore(model_, {}, tree_.next_id());
  ASSERT_TRUE(restored);
  EXPECT_TRUE(restored->started());
  EXPECT_FALSE(restored->initial_trigger());
}

TEST_F(Forget, AFailedBeforeInstanceStaysWhileItsPrecedenceScopeIsLive) {
  const GoalId stage = raise("stage", 1);
  const GoalId extra{stage.value + 1};
  const GoalId first = raise("first", 1, extra);
  ASSERT_TRUE(tree_.failed(first));
  EXPECT_EQ(tree_.find(stage)->state, GoalState::kActive);  // an OR parent: Extra is still live
  const GoalId then = raise("then", 1, extra);
  EXPECT_EQ(tree_.find(then)->state, GoalState::kFailed);  // its `before` failed in its scope
  // Two Failed children: either may go as far as the OR rule is concerned, but every later Then
  // of this Stage fails because of First, so First stays.
  EXPECT_TRUE(tree_.forgettable(then));
  EXPECT_FALSE(tree_.forgettable(first));
  const GoalId second = raise("first", 2, extra);
  ASSERT_TRUE(tree_.failed(second));
  EXPECT_TRUE(tree_.forgettable(first));  // another Failed First still holds the scope
  EXPECT_EQ(tree_.forget(first).size(), 1u);
  EXPECT_FALSE(tree_.forgettable(second));
  EXPECT_EQ(tree_.find(raise("then", 2, extra))->state, GoalState::kFailed);  // as before
}

TEST_F(Forget, AKeptInstanceAndItsAncestorsStay) {
  ASSERT_TRUE(tree_.failed(GoalId{2}));  // the root fails; everything is final
  const std::vector<GoalInstance> gone = tree_.forget(GoalId{1}, [](GoalId id) { return id == GoalId{2}; });
  EXPECT_TRUE(gone.empty());  // Watch stays, so its parent stays
  EXPECT_EQ(tree_.instances().size(), 2u);
  EXPECT_EQ(tree_.forget(GoalId{1}).size(), 2u);
}

// --- the bounded live state against an unbounded one: random organizations ------------------

// An organization around a goal model: one role (capability c) achieves every leaf (1 or 0.5),
// one agent type possesses c.
Organization organization_of(GoalModel m, std::mt19937_64& rng) {
  Organization org;
  org.name = "random";
  org.goals = std::move(m);
  org.capabilities = {{CapabilityId{"c"}, "", {}}};
  Role role{RoleId{"R"}, {CapabilityId{"c"}}, {}, {}, RcfKind::kMean, "", {}};
  for (GoalClassId leaf : org.goals.leaves()) role.achieves[leaf] = rng() % 2 == 0 ? 1.0 : 0.5;
  org.roles = {role};
  org.agent_types = {{AgentTypeId{"T"}, {{CapabilityId{"c"}, 1.0}}, "", {}}};
  org.policies.behavioural = {{"unassignable", "escalate", {}}};
  return org;
}

// A random organization: a class tree of depth <= 3 under an AND root, AND and OR parents,
// classes triggered from leaves below their parent class (parameter n), negative triggers,
// precedences; one role for every leaf, one agent type. Retried until validate() accepts it.
Organization random_org(std::mt19937_64& rng) {
  const auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  for (;;) {
    GoalModel m;
    m.root = GoalClassId{"G0"};
    std::vector<GoalClass> classes(1);
    classes[0].id = m.root;
    std::vector<int> depth{0};
    std::vector<std::size_t> parent_of{0};
    std::size_t next = 1;
    for (std::size_t i = 0; i < classes.size() && classes.size() < 12; ++i) {
      const bool branch = i == 0 || (depth[i] < 3 && rng() % 100 < 40);
      if (!branch) continue;
      classes[i].decomposition = (i != 0 && rng() % 2 == 0) ? Decomposition::kOr : Decomposition::kAnd;
      const std::size_t kids = 1 + pick(i == 0 ? 4 : 3);
      for (std::size_t k = 0; k < kids && classes.size() < 12; ++k) {
        GoalClass c;
        c.id = GoalClassId{"G" + std::to_string(next++)};
        classes[i].children.push_back(c.id);
        classes.push_back(std::move(c));
        depth.push_back(depth[i] + 1);
        parent_of.push_back(i);
      }
    }
    const auto subtree_leaves = [&](std::size_t top) {
      std::vector<std::size_t> out;
      for (std::size_t j = 0; j < classes.size(); ++j) {
        std::size_t cur = j;
        while (cur != top && cur != 0) cur = parent_of[cur];
        if (cur == top && classes[j].children.empty()) out.push_back(j);
      }
      return out;
    };
    // Triggers (positive: into a class, from a leaf under its parent class).
    std::vector<bool> triggered(classes.size(), false);
    std::size_t events = 0;
    for (std::size_t j = 1; j < classes.size(); ++j) {
      if (rng() % 100 >= 55) continue;
      std::vector<std::size_t> froms = subtree_leaves(parent_of[j]);
      std::erase(froms, j);
      if (froms.empty()) continue;
      const std::string ev = "e" + std::to_string(events++);
      m.events.push_back({EventClassId{ev}, {{"n", ParamType::kInt, {}}}, "", {}});
      m.triggers.push_back({classes[froms[pick(froms.size())]].id, classes[j].id, EventClassId{ev}, false, {}});
      triggered[j] = true;
    }
    // Parameters: triggered classes have n; the others inherit it from a parent that has it.
    std::vector<bool> has_n(classes.size(), false);
    for (std::size_t j = 1; j < classes.size(); ++j) {  // parents come before their children
      has_n[j] = triggered[j] || has_n[parent_of[j]];
      if (has_n[j]) classes[j].params.push_back({"n", ParamType::kInt, {}});
    }
    const std::vector<std::size_t> leaves = subtree_leaves(0);
    for (int k = 0; k < 2; ++k) {  // negative triggers
      if (rng() % 2 == 0) continue;
      std::vector<std::size_t> targets;
      for (std::size_t j = 1; j < classes.size(); ++j) {
        if (has_n[j]) targets.push_back(j);
      }
      if (targets.empty()) break;
      const std::string ev = "x" + std::to_string(k);
      m.events.push_back({EventClassId{ev}, {{"n", ParamType::kInt, {}}}, "", {}});
      m.triggers.push_back(
          {classes[leaves[pick(leaves.size())]].id, classes[targets[pick(targets.size())]].id, EventClassId{ev}, true, {}});
    }
    for (int k = 0; k < 2; ++k) {  // precedences
      if (rng() % 100 >= 60) continue;
      const std::size_t b = 1 + pick(classes.size() - 1);
      const std::size_t a = 1 + pick(classes.size() - 1);
      m.precedences.push_back({classes[b].id, classes[a].id, {}});
    }
    // Worth running: events can be raised from the start (a trigger from a leaf the initial
    // trigger creates) and more than one class is triggered.
    const auto initial = [&](std::size_t j) {
      for (std::size_t cur = j; cur != 0; cur = parent_of[cur]) {
        if (triggered[cur]) return false;
      }
      return true;
    };
    std::size_t positive = 0;
    bool startable = false;
    for (const Trigger& trig : m.triggers) {
      if (trig.negative) continue;
      ++positive;
      for (std::size_t j = 0; j < classes.size(); ++j) {
        if (classes[j].id == trig.from && initial(j)) startable = true;
      }
    }
    if (positive < 2 || !startable) continue;
    m.goals = std::move(classes);
    m.link();
    auto errors = validate(m);
    if (has_errors(errors)) {  // mostly a precedence that closes a cycle: drop them and retry
      m.precedences.clear();
      if (has_errors(validate(m))) continue;
    }
    Organization org = organization_of(std::move(m), rng);
    if (has_errors(validate(org))) continue;
    return org;
  }
}

// A value of `type` from a small pool, so that events repeat (duplicates, negative matches).
Value random_value(ParamType type, std::mt19937_64& rng) {
  const auto k = static_cast<std::int64_t>(rng() % 4);
  switch (type) {
    case ParamType::kBool: return k % 2 == 0;
    case ParamType::kInt: return k;
    case ParamType::kReal: return static_cast<double>(k) / 2.0;
    case ParamType::kString: return "s" + std::to_string(k);
    case ParamType::kPoint: return Point{static_cast<double>(k % 2), 1.0};
    case ParamType::kPolygon: return square(static_cast<double>(k % 3) + 1.0);
  }
  return false;
}

struct LiveGoal {
  GoalId id;
  GoalClassId cls;
  Params params;
  std::optional<GoalId> parent;
  GoalState state;
  std::vector<GoalId> live_children;
  bool operator==(const LiveGoal&) const = default;
};

void PrintTo(const LiveGoal& g, std::ostream* os) {
  *os << "goal " << g.id.value << " " << g.cls.value() << " " << to_string(g.state) << " (" << to_string(g.params) << ")";
}

std::vector<LiveGoal> live_goals(const ReplicatedState& s) {
  std::vector<LiveGoal> out;
  const GoalTree& t = s.control().goals();
  for (const auto& [id, g] : t.instances()) {
    if (is_final(g.state)) continue;
    LiveGoal l{id, g.cls, g.params, g.parent, g.state, {}};
    for (GoalId c : g.children) {
      if (!is_final(t.find(c)->state)) l.live_children.push_back(c);
    }
    out.push_back(std::move(l));
  }
  return out;
}

::testing::AssertionResult same_report(const StepReport& a, const StepReport& b) {
  const auto notices = [](const StepReport& r) {
    std::vector<std::string> out;
    for (const Notice& n : r.notices) out.push_back(n.on + "|" + n.action + "|" + n.text);
    return out;
  };
  if (a.goals.added != b.goals.added || a.goals.removed != b.goals.removed || a.goals.created != b.goals.created ||
      a.goals.changed != b.goals.changed) {
    return ::testing::AssertionFailure() << "goal changes differ";
  }
  if (a.reorganized != b.reorganized || a.mode != b.mode || a.added != b.added || a.withdrawn != b.withdrawn ||
      a.unassignable != b.unassignable || a.oaf != b.oaf) {
    return ::testing::AssertionFailure() << "reorganizations differ";
  }
  if (notices(a) != notices(b)) return ::testing::AssertionFailure() << "notices differ";
  return ::testing::AssertionSuccess();
}

// Every final instance the pruned tree holds is counted against the retention (retained()),
// or lies under one that is (it leaves with it), or is one the goal model may still need: it or
// a descendant is pinned or a Failed `before` instance, or its parent is live and it is not
// Removed; and a live parent keeps at most one uncounted final child per state.
::testing::AssertionResult holds_only_what_it_must(const ReplicatedState& s) {
  const GoalTree& t = s.control().goals();
  const GoalModel& m = t.model();
  const ControlState cs = s.control().state();
  std::set<GoalId> counted;
  for (const auto& [id, since] : s.retained()) counted.insert(id);
  const std::function<bool(const GoalInstance&)> anchors = [&](const GoalInstance& h) {
    const bool before = std::any_of(m.precedences.begin(), m.precedences.end(),
                                    [&](const Precedence& p) { return p.before == h.cls; });
    if (cs.goal_pins.contains(h.id) || (before && h.state == GoalState::kFailed)) return true;
    return std::any_of(h.children.begin(), h.children.end(), [&](GoalId c) { return anchors(*t.find(c)); });
  };
  std::map<std::pair<GoalId, GoalState>, int> uncounted_children;
  for (const auto& [id, g] : t.instances()) {
    if (!is_final(g.state)) continue;
    bool under_counted = false;
    for (const GoalInstance* cur = &g; cur != nullptr; cur = cur->parent ? t.find(*cur->parent) : nullptr) {
      if (counted.contains(cur->id)) under_counted = true;
    }
    if (under_counted || anchors(g)) continue;
    const bool parent_live = g.parent && !is_final(t.find(*g.parent)->state);
    if (parent_live && g.state != GoalState::kRemoved) {
      if (++uncounted_children[{*g.parent, g.state}] > 1) {
        return ::testing::AssertionFailure() << "live goal " << g.parent->value << " keeps two uncounted "
                                             << to_string(g.state) << " children";
      }
      continue;
    }
    return ::testing::AssertionFailure() << "final goal " << id.value << " is held for nothing";
  }
  return ::testing::AssertionSuccess();
}

// The tree, one instance a line, for failure messages.
std::string tree_text(const ReplicatedState& s) {
  std::string out;
  const GoalModel& m = s.control().goals().model();
  for (const auto& p : m.precedences) out += fmt::format("precedes {} -> {}\n", p.before, p.after);
  for (const auto& [id, g] : s.control().goals().instances()) {
    std::string kids;
    for (GoalId c : g.children) kids += fmt::format(" {}", c);
    out += fmt::format("{} {} {} parent {} children [{}]\n", id, g.cls, to_string(g.state),
                       g.parent ? g.parent->value : 0, kids);
  }
  return out;
}

std::size_t final_count(const ReplicatedState& s) {
  std::size_t n = 0;
  for (const auto& [id, g] : s.control().goals().instances()) n += is_final(g.state) ? 1u : 0u;
  return n;
}

// One run: the same random commands to a state with a tiny retention (sometimes restored from
// its own snapshot) and to an unbounded one; compared after every command.
void run_pruned_against_unbounded(const Organization& org, const std::vector<Agent>& team, std::uint64_t seed, int steps,
                                  std::size_t* archived_total) {
  std::mt19937_64 rng{seed};
  const auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  Retention tiny;
  tiny.final_goals = pick(3);
  tiny.final_age_ms = rng() % 4 == 0 ? static_cast<std::int64_t>(pick(30)) : 1'000'000'000;
  Retention unbounded;
  unbounded.final_goals = std::numeric_limits<std::size_t>::max();
  unbounded.final_age_ms = std::numeric_limits<std::int64_t>::max();
  auto start = [&](Retention r) {
    auto s = ReplicatedState::start(org, team, r);
    CADRE_EXPECTS(s.has_value());
    return std::move(*s);
  };
  ReplicatedState pruned = start(tiny);
  ReplicatedState full = start(unbounded);
  std::uint64_t seq = 0;
  std::int64_t now = 0;
  std::set<AgentId> lost;
  const GoalModel& m = org.goals;
  const auto some_agent = [&]() -> const Agent& { return team[pick(team.size())]; };
  for (int i = 0; i < steps; ++i) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed << " step " << i << " retention " << tiny.final_goals << "/"
                                      << tiny.final_age_ms);
    const GoalTree& t = full.control().goals();
    if (const GoalInstance* root = t.find(GoalId{1}); root == nullptr || is_final(root->state)) {
      pruned = start(tiny);  // the organization ended: a new one
      full = start(unbounded);
      seq = 0;
      lost.clear();
      continue;
    }
    std::vector<GoalId> active, active_leaves = t.active_leaves();
    for (const auto& [id, g] : t.instances()) {
      if (g.state == GoalState::kActive) active.push_back(id);
    }
    const auto any_goal = [&] { return GoalId{1 + rng() % t.next_id().value}; };  // forgotten ones too
    Command c{1, now += static_cast<std::int64_t>(1 + pick(10)), {}};
    const std::size_t inputs = 1 + pick(3);
    for (std::size_t k = 0; k < inputs; ++k) {
      Input in = Reorganize{};
      const auto dice = pick(100);
      if (dice < 50 && !m.triggers.empty()) {
        // Mostly a trigger with an Active instance of its `from` class to raise it from.
        std::vector<const Trigger*> ready;
        for (const Trigger& candidate : m.triggers) {
          if (std::any_of(active.begin(), active.end(), [&](GoalId id) { return t.find(id)->cls == candidate.from; })) {
            ready.push_back(&candidate);
          }
        }
        const Trigger& trig = (ready.empty() || pick(10) == 0) ? m.triggers[pick(m.triggers.size())] : *ready[pick(ready.size())];
        std::vector<GoalId> froms;
        for (GoalId id : active) {
          if (t.find(id)->cls == trig.from) froms.push_back(id);
        }
        const GoalId pursued = (froms.empty() || pick(10) == 0) ? any_goal() : froms[pick(froms.size())];
        AppEvent e{trig.event, {}, pursued};
        for (const ParamSpec& p : m.find_event(trig.event)->params) e.params.emplace(p.name, random_value(p.type, rng));
        in = std::move(e);
      } else if (dice < 85) {
        // Leaves that events do not create raise the events: they end rarely, or every
        // organization would be over in a few steps.
        std::vector<GoalId> ends;
        for (GoalId id : active_leaves) {
          if (m.is_event_triggered(t.find(id)->cls) || pick(40) == 0) ends.push_back(id);
        }
        if (ends.empty() && pick(5) != 0) continue;
        const GoalId g = (ends.empty() || pick(10) == 0) ? any_goal() : ends[pick(ends.size())];
        in = pick(12) == 0 ? Input{GoalFailed{g}} : Input{GoalAchieved{g}};
      } else if (dice < 90) {
        const Agent& a = some_agent();
        if (lost.contains(a.id)) {
          in = AgentJoined{a};
          lost.erase(a.id);
        } else {
          in = AgentLost{a.id};
          lost.insert(a.id);
        }
      } else if (dice < 95) {
        const GoalId g = active_leaves.empty() || pick(5) == 0 ? any_goal() : active_leaves[pick(active_leaves.size())];
        in = PinGoal{g, some_agent().id};
      } else if (dice < 98) {
        // Mostly a pinned goal (perhaps final by now): unpinning changes the policies.
        const ControlState cs = full.control().state();
        std::vector<GoalId> pinned;
        for (const auto& entry : cs.goal_pins) pinned.push_back(entry.first);
        in = UnpinGoal{pinned.empty() || pick(5) == 0 ? any_goal() : pinned[pick(pinned.size())]};
      }
      c.inputs.push_back(from("bridge/x", 1, ++seq, std::move(in)));
    }
    auto x = pruned.apply(c, pruned.applied_index() + 1);
    auto y = full.apply(c, full.applied_index() + 1);
    ASSERT_TRUE(x && y);
    ASSERT_TRUE(same_report(x->report, y->report));
    ASSERT_EQ(x->acks.size(), y->acks.size());
    for (std::size_t k = 0; k < x->acks.size(); ++k) {
      ASSERT_EQ(x->acks[k].watermark, y->acks[k].watermark);
      ASSERT_EQ(x->acks[k].rejected_seq, y->acks[k].rejected_seq) << x->acks[k].reason << " vs " << y->acks[k].reason;
    }
    ASSERT_TRUE(y->archived.empty());
    *archived_total += x->archived.size();
    for (const GoalInstance& g : x->archived) {
      ASSERT_TRUE(is_final(g.state));
      ASSERT_EQ(pruned.control().goals().find(g.id), nullptr);
      ASSERT_EQ(full.control().goals().find(g.id)->state, g.state);
    }
    ASSERT_EQ(live_goals(pruned), live_goals(full));
    ASSERT_EQ(pruned.control().assignments(), full.control().assignments());
    ASSERT_EQ(pruned.control().goals().next_id(), full.control().goals().next_id());
    ASSERT_EQ(full.control().goals().instances().size(), full.control().goals().next_id().value - 1);
    for (const auto& [id, g] : pruned.control().goals().instances()) {
      ASSERT_EQ(full.control().goals().find(id)->state, g.state);  // what is kept is as it was
    }
    ASSERT_LE(pruned.retained_finals(), tiny.final_goals);
    ASSERT_TRUE(holds_only_what_it_must(pruned)) << tree_text(pruned);
    if (pick(20) == 0) {  // the pruned one goes through its own snapshot
      auto back = ReplicatedState::restore(org, pruned.snapshot(), tiny);
      ASSERT_TRUE(back) << back.error().message;
      ASSERT_EQ(digests(*back), digests(pruned));
      pruned = std::move(*back);
    }
  }
}

TEST(ReplicatedRetention, APrunedStateDecidesExactlyAsAnUnboundedOneOnRandomOrganizations) {
  std::size_t archived = 0;
  std::vector<Agent> team;
  for (int i = 1; i <= 3; ++i) team.push_back(Agent{AgentId{"a" + std::to_string(i)}, {AgentTypeId{"T"}}, {{CapabilityId{"c"}, 1.0}}, {}});
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    std::mt19937_64 rng{seed * 7919};
    const Organization org = random_org(rng);
    run_pruned_against_unbounded(org, team, seed, 250, &archived);
    if (::testing::Test::HasFatalFailure()) return;
  }
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {  // precedence inside an OR parent
    std::mt19937_64 rng{seed};
    run_pruned_against_unbounded(organization_of(jobs_model(), rng), team, 500 + seed, 250, &archived);
    if (::testing::Test::HasFatalFailure()) return;
  }
  for (const std::string name : {"ied", "wildfire"}) {
    SCOPED_TRACE(name);
    const Organization org = load_org("config/organizations/" + name + ".yaml");
    auto shipped_team = config::load_team(std::string{CADRE_SOURCE_DIR} + "/config/teams/" + (name == "ied" ? "lab" : name) + ".yaml", org);
    ASSERT_TRUE(shipped_team) << shipped_team.error().message;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      run_pruned_against_unbounded(org, shipped_team->agents, 1000 + seed, 200, &archived);
      if (::testing::Test::HasFatalFailure()) return;
    }
  }
  EXPECT_GT(archived, 2000u);  // the pruned states did forget, a lot
}

// --- a long mission cycle keeps the live state bounded --------------------------------------

TEST(ReplicatedRetention, ALongPatrolCycleKeepsTheGoalTreeBoundedByTheRetention) {
  Retention r;
  r.final_goals = 64;
  ReplicatedState s = started(r);
  (void)step(s, 1, 1, {from("bridge/laptop", 1, 1, monitor(100))});
  std::uint64_t laptop = 1, patroller = 0;
  std::size_t archived = 0, inputs = 1, largest = 0;
  std::int64_t now = 1;
  constexpr std::size_t kPairsPerCommand = 10;
  while (inputs < 100'000) {
    std::vector<Envelope> batch;
    const std::uint64_t first = s.control().goals().next_id().value;  // each patrol makes one PatrolArea
    for (std::size_t k = 0; k < kPairsPerCommand; ++k) {
      ++laptop;
      batch.push_back(from("bridge/laptop", 1, laptop, patrol("area-" + std::to_string(laptop))));
      batch.push_back(from("bridge/patroller-1", 1, ++patroller, GoalAchieved{GoalId{first + k}}));
    }
    inputs += batch.size();
    Applied a = step(s, 1, ++now, std::move(batch));
    for (const Ack& ack : a.acks) ASSERT_EQ(ack.rejected_seq, 0u) << ack.reason;
    archived += a.archived.size();
    largest = std::max(largest, goal_count(s));
    // 4 live (MonitorIEDs, InteractWithUser, MonitorArea, DivideArea), the retention, and the
    // one Achieved PatrolArea that MonitorArea keeps (its AND rule reads "one is Achieved").
    ASSERT_LE(goal_count(s), 4 + r.final_goals + 1);
    ASSERT_LE(s.retained_finals(), r.final_goals);
  }
  const std::uint64_t patrols = laptop - 1;
  EXPECT_EQ(archived + final_count(s), patrols);  // every PatrolArea was achieved and kept or archived
  EXPECT_GE(archived, patrols - r.final_goals - 1);
  EXPECT_EQ(largest, 4 + r.final_goals);  // 64 Achieved PatrolAreas: any of them may go but the last
  EXPECT_EQ(s.control().goals().find(GoalId{3})->state, GoalState::kActive);  // MonitorArea goes on
}

TEST(ReplicatedRetention, FinalInstancesOlderThanTheAgeLeaveAlthoughFewAreKept) {
  Retention r;
  r.final_goals = 1000;
  r.final_age_ms = 500;
  ReplicatedState s = started(r);
  (void)step(s, 1, 1000, {from("bridge/laptop", 1, 1, monitor(10)), from("bridge/laptop", 1, 2, patrol("A")),
                          from("bridge/laptop", 1, 3, patrol("B")), from("bridge/laptop", 1, 4, patrol("C"))});
  (void)step(s, 1, 1000, {from("bridge/p", 1, 1, GoalAchieved{GoalId{5}}), from("bridge/p", 1, 2, GoalAchieved{GoalId{6}})});
  EXPECT_EQ(s.retained(), (std::vector<std::pair<GoalId, std::int64_t>>{{GoalId{5}, 1000}, {GoalId{6}, 1000}}));
  EXPECT_TRUE(step(s, 1, 1500, {}).archived.empty());  // 500 ms old: not older than the age
  Applied late = step(s, 1, 1501, {});
  ASSERT_EQ(late.archived.size(), 1u);  // 5 goes; 6 is MonitorArea's one Achieved PatrolArea and stays
  EXPECT_EQ(late.archived[0].id, GoalId{5});
  EXPECT_EQ(late.archived[0].state, GoalState::kAchieved);
  EXPECT_EQ(s.retained_finals(), 0u);
  ASSERT_NE(s.control().goals().find(GoalId{6}), nullptr);
  // A leader whose clock is behind does not turn the state's clock back.
  (void)step(s, 2, 10, {from("bridge/p", 1, 3, GoalAchieved{GoalId{7}})});
  EXPECT_EQ(s.clock_ms(), 1501);
  EXPECT_EQ(s.retained(), (std::vector<std::pair<GoalId, std::int64_t>>{{GoalId{7}, 1501}}));
}

}  // namespace
}  // namespace cadre::reorg
