// ReorgService: a replica's steps — joining agents, liveliness loss, acks, replication, take-over.
#include "cadre/reorg/service.hpp"

#include <gtest/gtest.h>

#include "cadre/reorg/codec.hpp"
#include "cadre/testing/models.hpp"

namespace cadre::reorg {
namespace {

Organization org() {
  Organization o;
  o.goals = testing::ModelBuilder{"Root"}
                .goal("Root", Decomposition::kAnd, {"Watch", "Go"})
                .leaf("Watch")
                .leaf("Go", {{"n", ParamType::kInt}})
                .event("go", {{"n", ParamType::kInt}})
                .trigger("Watch", "Go", "go")
                .build();
  o.capabilities = {{CapabilityId{"move"}, "", {}}, {CapabilityId{"ui"}, "", {}}};
  o.roles = {{RoleId{"Mover"}, {CapabilityId{"move"}}, {}, {{GoalClassId{"Go"}, 1.0}}, RcfKind::kMean, "", {}},
             {RoleId{"Watcher"}, {CapabilityId{"ui"}}, {}, {{GoalClassId{"Watch"}, 1.0}}, RcfKind::kMean, "", {}}};
  o.agent_types = {{AgentTypeId{"Robot"}, {{CapabilityId{"move"}, 1.0}}, "", {}},
                   {AgentTypeId{"Laptop"}, {{CapabilityId{"ui"}, 1.0}}, "", {}}};
  return o;
}

Agent robot(const std::string& id, double move = 1.0) {
  return {AgentId{id}, {AgentTypeId{"Robot"}}, {{CapabilityId{"move"}, move}}, {}};
}
Agent laptop() { return {AgentId{"laptop"}, {AgentTypeId{"Laptop"}}, {{CapabilityId{"ui"}, 1.0}}, {}}; }

struct Replica {
  explicit Replica(const std::string& id, std::int32_t strength)
      : svc({id, strength, 1000}, org(), [] {
          ReplicaLog log{ControlComponent{org()}};
          EXPECT_TRUE(log.start());
          return log;
        }(), journal, 0) {}
  MemoryJournal journal;
  ReorgService svc;
};

ServiceStep with_agents(std::int64_t now, std::vector<Agent> agents) {
  ServiceStep s;
  s.now_ms = now;
  for (const auto& a : agents) s.alive.insert(a.id);
  s.agent_states = std::move(agents);
  return s;
}

// The grace period runs from a replica's first step.
void boot(Replica& r, const std::vector<Agent>& agents) { ASSERT_TRUE(r.svc.step(with_agents(0, agents))); }

const Assignment* find(const ReorgService& svc, const std::string& cls) {
  for (const auto& a : svc.log().control().assignments()) {
    if (svc.log().control().goals().find(a.goal)->cls.value() == cls) return &a;
  }
  return nullptr;
}

TEST(ReorgService, ASingleReplicaBecomesPrimaryAfterTheGracePeriod) {
  Replica r{"a", 10};
  auto early = r.svc.step(with_agents(0, {laptop()}));
  ASSERT_TRUE(early);
  EXPECT_FALSE(early->primary);
  auto later = r.svc.step(with_agents(1000, {laptop()}));
  ASSERT_TRUE(later);
  EXPECT_TRUE(later->primary);
  EXPECT_TRUE(later->took_over);
  EXPECT_EQ(later->epoch, next_epoch(0, 10));
  ASSERT_EQ(later->assignments.size(), 1u);  // laptop watches
  EXPECT_EQ(later->assignments[0].agent.value(), "laptop");
}

TEST(ReorgService, AnnouncedAgentsJoinAndALostOneIsReplaced) {
  Replica r{"a", 10};
  boot(r, {laptop(), robot("r1"), robot("r2")});
  ASSERT_TRUE(r.svc.step(with_agents(1000, {laptop(), robot("r1"), robot("r2")})));
  ServiceStep ev = with_agents(1100, {laptop(), robot("r1"), robot("r2")});
  ev.envelopes = {{"bridge/laptop", 1, AppEvent{EventClassId{"go"}, {{"n", std::int64_t{1}}}, GoalId{2}}}};
  auto out = r.svc.step(ev);
  ASSERT_TRUE(out);
  ASSERT_EQ(out->acks.size(), 1u);
  EXPECT_EQ(out->acks[0], (Ack{"bridge/laptop", 1, next_epoch(0, 10), 0, ""}));
  const Assignment* go = find(r.svc, "Go");
  ASSERT_NE(go, nullptr);
  const std::string holder = go->agent.value();
  const std::string other = holder == "r1" ? "r2" : "r1";
  // The holder's liveliness is lost: the goal moves, the old assignment is replaced.
  auto lost = r.svc.step(with_agents(1200, {laptop(), robot(other)}));
  ASSERT_TRUE(lost);
  ASSERT_EQ(lost->assignments.size(), 1u);
  EXPECT_EQ(lost->assignments[0].agent.value(), other);
  EXPECT_TRUE(lost->acks.empty());  // the service's own observations are not acknowledged
}

TEST(ReorgService, ResentInputIsAcknowledgedAgainButAppliedOnce) {
  Replica r{"a", 10};
  boot(r, {laptop(), robot("r1")});
  ASSERT_TRUE(r.svc.step(with_agents(1000, {laptop(), robot("r1")})));
  ServiceStep ev = with_agents(1100, {laptop(), robot("r1")});
  ev.envelopes = {{"bridge/laptop", 1, AppEvent{EventClassId{"go"}, {{"n", std::int64_t{1}}}, GoalId{2}}}};
  ASSERT_TRUE(r.svc.step(ev));
  const auto goals = r.svc.log().control().goals().instances().size();
  ev.now_ms = 1200;
  auto again = r.svc.step(ev);
  ASSERT_TRUE(again);
  ASSERT_EQ(again->acks.size(), 1u);
  EXPECT_EQ(again->acks[0].watermark, 1u);
  EXPECT_TRUE(again->replicate.empty());
  EXPECT_EQ(r.svc.log().control().goals().instances().size(), goals);
}

TEST(ReorgService, BadInputIsRejectedWithALoggedReasonAndChangesNothingElse) {
  Replica r{"a", 10};
  boot(r, {laptop(), robot("r1")});
  ASSERT_TRUE(r.svc.step(with_agents(1000, {laptop(), robot("r1")})));
  const std::string before = encode(r.svc.log().control().state()).dump();
  Agent alien{AgentId{"x"}, {AgentTypeId{"Submarine"}}, {}, {}};
  ServiceStep bad = with_agents(1100, {laptop(), robot("r1"), alien});
  bad.envelopes = {{"console/op", 1, AppEvent{EventClassId{"explode"}, {}, GoalId{2}}},
                   {"console/op", 2, GoalAchieved{GoalId{999}}},
                   {"console/op", 0, AgentLost{AgentId{"r1"}}}};
  auto out = r.svc.step(bad);
  ASSERT_TRUE(out);
  ASSERT_EQ(out->log.size(), 4u);
  EXPECT_NE(out->log[0].find("unknown agent type 'Submarine'"), std::string::npos) << out->log[0];
  EXPECT_NE(out->log[1].find("unknown event class 'explode'"), std::string::npos) << out->log[1];
  EXPECT_NE(out->log[2].find("unknown goal 999"), std::string::npos) << out->log[2];
  EXPECT_NE(out->log[3].find("refused"), std::string::npos) << out->log[3];
  ASSERT_EQ(out->acks.size(), 1u);
  EXPECT_EQ(out->acks[0].watermark, 2u);
  EXPECT_EQ(out->acks[0].rejected_seq, 2u);
  // Goals, agents and assignments are as they were (watermarks moved; the state did not).
  auto after = encode(r.svc.log().control().state());
  EXPECT_EQ(after.dump(), before);
}

// a becomes primary; b follows it, asks for its snapshot and installs it. a's first output.
std::optional<ServiceOutput> primary_with_backup(Replica& a, Replica& b, const std::vector<Agent>& agents) {
  boot(a, agents);
  boot(b, agents);
  ServiceStep sa = with_agents(1000, agents);
  sa.peers = {b.svc.status()};
  auto oa = a.svc.step(sa);
  if (!oa || !oa->primary) return std::nullopt;
  // b sees a primary it has not followed: it asks for a snapshot and installs it first.
  ServiceStep first = with_agents(1000, agents);
  first.peers = {a.svc.status()};
  if (!b.svc.step(first) || !b.svc.status().needs_snapshot) return std::nullopt;
  first.snapshot = a.svc.log().snapshot();
  first.snapshot_epoch = a.svc.epoch();
  if (!b.svc.step(first) || b.svc.status().needs_snapshot) return std::nullopt;
  return std::move(*oa);
}

TEST(ReorgService, OneStepIsOneBatchAndItsLastEntryClosesItForTheBackups) {
  Replica a{"a", 10};
  Replica b{"b", 5};
  auto agents = std::vector<Agent>{laptop(), robot("r1"), robot("r2")};
  ASSERT_TRUE(primary_with_backup(a, b, agents));

  ServiceStep ev = with_agents(1010, agents);
  ev.peers = {b.svc.status()};
  for (int i = 1; i <= 5; ++i) {
    ev.envelopes.push_back({"bridge/laptop", static_cast<std::uint64_t>(i), AppEvent{EventClassId{"go"}, {{"n", std::int64_t{i}}}, GoalId{2}}});
  }
  auto o = a.svc.step(ev);
  ASSERT_TRUE(o);
  ASSERT_EQ(o->replicate.size(), 5u);
  for (std::size_t i = 0; i + 1 < o->replicate.size(); ++i) EXPECT_FALSE(o->replicate[i].closes_batch) << i;
  EXPECT_TRUE(o->replicate.back().closes_batch);
  EXPECT_EQ(o->assignments.size(), 5u);  // the five goals, placed together
  // The journal holds the same boundary, so a recovery flushes where the primary did.
  auto journaled = a.journal.load();
  ASSERT_TRUE(journaled);
  ASSERT_FALSE(journaled->entries.empty());
  EXPECT_TRUE(journaled->entries.back().closes_batch);
  ServiceStep sb;
  sb.now_ms = ev.now_ms;
  sb.peers = {a.svc.status()};
  sb.entries = o->replicate;
  ASSERT_TRUE(b.svc.step(sb));
  EXPECT_FALSE(b.svc.log().batch_open());
  EXPECT_EQ(encode(b.svc.log().control().state()), encode(a.svc.log().control().state()));
}

TEST(ReorgService, BackupHoldsThePrimarysStateAndTakesOverWithoutLosingAnything) {
  Replica a{"a", 10};
  Replica b{"b", 5};
  auto agents = std::vector<Agent>{laptop(), robot("r1"), robot("r2")};
  auto oa = primary_with_backup(a, b, agents);
  ASSERT_TRUE(oa);
  for (int i = 1; i <= 3; ++i) {
    ServiceStep ev = with_agents(1000 + 10 * i, agents);
    ev.envelopes = {{"bridge/laptop", static_cast<std::uint64_t>(i), AppEvent{EventClassId{"go"}, {{"n", std::int64_t{i}}}, GoalId{2}}}};
    ev.peers = {b.svc.status()};
    auto o = a.svc.step(ev);
    ASSERT_TRUE(o);
    ServiceStep sb;
    sb.now_ms = ev.now_ms;
    sb.peers = {a.svc.status()};
    sb.entries = oa->replicate;
    sb.entries.insert(sb.entries.end(), o->replicate.begin(), o->replicate.end());
    oa->replicate.clear();
    auto ob = b.svc.step(sb);
    ASSERT_TRUE(ob);
    EXPECT_FALSE(ob->primary);
  }
  EXPECT_EQ(encode(b.svc.log().control().state()), encode(a.svc.log().control().state()));
  // a dies (its liveliness is lost): b takes over at once (takeover_ms 0) and publishes everything.
  ReplicaView dead = a.svc.status();
  dead.alive = false;
  ServiceStep sb = with_agents(2000, agents);
  sb.peers = {dead};
  auto took = b.svc.step(sb);
  ASSERT_TRUE(took);
  EXPECT_TRUE(took->took_over);
  EXPECT_EQ(took->epoch, next_epoch(a.svc.epoch(), 5));
  EXPECT_EQ(took->assignments.size(), a.svc.log().control().assignments().size());
  // The laptop resends input 3 (it never saw the ack): acknowledged, not applied twice.
  sb.now_ms = 3100;
  sb.envelopes = {{"bridge/laptop", 3, AppEvent{EventClassId{"go"}, {{"n", std::int64_t{3}}}, GoalId{2}}}};
  auto resent = b.svc.step(sb);
  ASSERT_TRUE(resent);
  ASSERT_EQ(resent->acks.size(), 1u);
  EXPECT_EQ(resent->acks[0].watermark, 3u);
  EXPECT_EQ(resent->acks[0].epoch, took->epoch);
  EXPECT_EQ(b.svc.log().control().goals().instances().size(), a.svc.log().control().goals().instances().size());
}

TEST(ReorgService, APrimaryThatSeesAStrongerPrimaryOfTheSameEpochStepsDown) {
  Replica a{"a", 10};
  Replica b{"b", 5};
  boot(a, {laptop()});
  boot(b, {laptop()});
  ASSERT_TRUE(a.svc.step(with_agents(1000, {laptop()})));
  ASSERT_TRUE(b.svc.step(with_agents(1000, {laptop()})));  // partitioned: both primary, epoch 1
  ASSERT_TRUE(a.svc.primary() && b.svc.primary());
  ServiceStep healed = with_agents(1100, {laptop()});
  healed.peers = {a.svc.status()};
  auto out = b.svc.step(healed);
  ASSERT_TRUE(out);
  EXPECT_FALSE(out->primary);
  healed.peers = {b.svc.status()};
  auto still = a.svc.step(healed);
  ASSERT_TRUE(still);
  EXPECT_TRUE(still->primary);
}

ServiceStep go_event(std::int64_t now, const std::vector<Agent>& agents, std::uint64_t seq) {
  ServiceStep s = with_agents(now, agents);
  s.envelopes = {{"bridge/laptop", seq, AppEvent{EventClassId{"go"}, {{"n", static_cast<std::int64_t>(seq)}}, GoalId{2}}}};
  return s;
}

// a primary, b a backup that has replayed nothing yet.
struct Pair {
  Replica a{"a", 10};
  Replica b{"b", 5};
  std::vector<Agent> agents{laptop(), robot("r1")};
  Pair() {
    boot(a, agents);
    boot(b, agents);
    ServiceStep s = with_agents(1000, agents);
    ReplicaView bv = b.svc.status();
    s.peers = {bv};
    EXPECT_TRUE(a.svc.step(s));
    EXPECT_TRUE(a.svc.primary());
  }
};

// What a backup is behind by is taken to be in flight until its index has stood still for
// resend_after_ms: then the entries it lacks are sent again, and again after each further such
// interval. (Re-sending at every step had each entry sent and decoded two or three times.)
TEST(ReorgService, ALaggingBackupGetsTheEntriesItLacksAgainOnlyOnceItsIndexStandsStill) {
  Pair p;  // b reported index 0 at t = 1000
  ReplicaView behind = p.b.svc.status();
  ASSERT_GT(p.a.svc.log().last_index(), 0u);
  auto step_at = [&](std::int64_t now, std::uint64_t seq, const ReplicaView& peer) {
    ServiceStep ev = go_event(now, p.agents, seq);
    ev.peers = {peer};
    auto o = p.a.svc.step(ev);
    EXPECT_TRUE(o);
    return o ? o->replicate : std::vector<LogEntry>{};
  };
  auto sent = step_at(1100, 1, behind);
  ASSERT_FALSE(sent.empty());
  EXPECT_GT(sent.front().index, 1u) << "sent again although b's index stood still for only 100 ms";
  EXPECT_EQ(sent.back().index, p.a.svc.log().last_index());
  sent = step_at(1250, 2, behind);  // 250 ms still: everything after b's index 0
  ASSERT_FALSE(sent.empty());
  EXPECT_EQ(sent.front().index, 1u);
  EXPECT_EQ(sent.back().index, p.a.svc.log().last_index());
  sent = step_at(1300, 3, behind);  // sent again 50 ms ago: only the new entry
  ASSERT_FALSE(sent.empty());
  EXPECT_GT(sent.front().index, 1u);
  sent = step_at(1500, 4, behind);  // another 250 ms: again
  ASSERT_FALSE(sent.empty());
  EXPECT_EQ(sent.front().index, 1u);
  // A backup whose index moves, one entry behind at every step, is never sent anything twice.
  ReplicaView moving = behind;
  for (std::uint64_t seq = 5; seq <= 12; ++seq) {
    const std::uint64_t before = p.a.svc.log().last_index();
    moving.last_index = before - 1;
    sent = step_at(1500 + 100 * static_cast<std::int64_t>(seq), seq, moving);
    ASSERT_FALSE(sent.empty());
    EXPECT_GT(sent.front().index, before) << seq;
  }
}

// The digests of a replica's state are computed once its log index has stood still for
// digest_quiet_ms (250) and reported only while it stays there; replicas in step agree.
TEST(ReorgService, DigestsAreReportedAtTheIndexTheyAreOfAndAgreeOnReplicasInStep) {
  Replica a{"a", 10};
  Replica b{"b", 5};
  auto agents = std::vector<Agent>{laptop(), robot("r1"), robot("r2")};
  ASSERT_TRUE(primary_with_backup(a, b, agents));
  ServiceStep ev = go_event(1010, agents, 1);
  ev.envelopes.push_back({"bridge/laptop", 2, AppEvent{EventClassId{"go"}, {{"n", std::int64_t{2}}}, GoalId{2}}});
  ev.peers = {b.svc.status()};
  auto o = a.svc.step(ev);
  ASSERT_TRUE(o);
  EXPECT_EQ(a.svc.status().digests, ReplicaDigests{}) << "the index has just moved";
  ServiceStep sb;
  sb.now_ms = 1010;
  sb.peers = {a.svc.status()};
  sb.entries = o->replicate;
  ASSERT_TRUE(b.svc.step(sb));
  ServiceStep idle = with_agents(2010, agents);
  idle.peers = {b.svc.status()};
  ASSERT_TRUE(a.svc.step(idle));
  const ReplicaDigests at_a = a.svc.status().digests;
  EXPECT_NE(at_a.state, 0u);
  EXPECT_NE(at_a.applied, 0u);
  EXPECT_EQ(digests(a.svc.log()), at_a);
  EXPECT_EQ(digests(b.svc.log()), at_a);
  // The backup compares with the primary at the same index: equal, so it goes on.
  sb.now_ms = 2010;
  sb.entries.clear();
  sb.peers = {a.svc.status()};
  auto ob = b.svc.step(sb);
  ASSERT_TRUE(ob);
  EXPECT_FALSE(b.svc.status().needs_snapshot);
  EXPECT_EQ(b.svc.status().digests, at_a);
  // Another event: another state, other digests (in both parts when a watermark moved).
  ServiceStep ev3 = go_event(3010, agents, 3);
  ev3.peers = {b.svc.status()};
  ASSERT_TRUE(a.svc.step(ev3));
  EXPECT_EQ(a.svc.status().digests, ReplicaDigests{});
  ServiceStep still = with_agents(3200, agents);
  still.peers = {b.svc.status()};
  ASSERT_TRUE(a.svc.step(still));
  EXPECT_EQ(a.svc.status().digests, ReplicaDigests{}) << "the index stood still for 190 ms only";
  still.now_ms = 3260;
  ASSERT_TRUE(a.svc.step(still));
  const ReplicaDigests after = a.svc.status().digests;
  ASSERT_NE(after, ReplicaDigests{});
  EXPECT_NE(after.state, at_a.state);
  EXPECT_NE(after.applied, at_a.applied);
  // A snapshot restores to the same digests.
  auto restored = ReplicaLog::restore(org(), a.svc.log().snapshot());
  ASSERT_TRUE(restored);
  EXPECT_EQ(digests(*restored), after);
}

// A backup whose state differs from the primary's at the same index (here: an entry altered on
// the way) finds out from the primary's digests and asks for its snapshot.
TEST(ReorgService, ABackupThatDiffersFromThePrimaryAtTheSameIndexAsksForItsSnapshot) {
  Replica a{"a", 10};
  Replica b{"b", 5};
  auto agents = std::vector<Agent>{laptop(), robot("r1"), robot("r2")};
  ASSERT_TRUE(primary_with_backup(a, b, agents));
  ServiceStep ev = go_event(1010, agents, 1);
  ev.peers = {b.svc.status()};
  auto o = a.svc.step(ev);
  ASSERT_TRUE(o);
  ASSERT_FALSE(o->replicate.empty());
  std::vector<LogEntry> altered = o->replicate;
  for (LogEntry& e : altered) {
    if (auto* app = std::get_if<AppEvent>(&e.envelope.input)) {
      app->params["n"] = std::int64_t{99};
      e.input_json.clear();
    }
  }
  ServiceStep sb;
  sb.now_ms = 1010;
  sb.peers = {a.svc.status()};
  sb.entries = altered;
  ASSERT_TRUE(b.svc.step(sb));
  ASSERT_EQ(b.svc.log().last_index(), a.svc.log().last_index());
  ServiceStep idle = with_agents(2010, agents);
  idle.peers = {b.svc.status()};
  ASSERT_TRUE(a.svc.step(idle));
  ASSERT_NE(a.svc.status().digests, ReplicaDigests{});
  sb.now_ms = 2010;
  sb.entries.clear();
  sb.peers = {a.svc.status()};
  auto ob = b.svc.step(sb);
  ASSERT_TRUE(ob);
  EXPECT_TRUE(b.svc.status().needs_snapshot);
  ASSERT_FALSE(ob->log.empty());
  EXPECT_NE(ob->log.back().find("differs from primary a at log index"), std::string::npos) << ob->log.back();
  // The snapshot brings it back in step.
  sb.snapshot = a.svc.log().snapshot();
  sb.snapshot_epoch = a.svc.epoch();
  ASSERT_TRUE(b.svc.step(sb));
  EXPECT_FALSE(b.svc.status().needs_snapshot);
  EXPECT_EQ(digests(b.svc.log()), a.svc.status().digests);
}

TEST(ReorgService, AnAckWaitsUntilEveryLiveBackupHasTheEntry) {
  Pair p;
  ServiceStep ev = go_event(1100, p.agents, 1);
  ReplicaView behind = p.b.svc.status();
  ev.peers = {behind};
  auto held = p.a.svc.step(ev);
  ASSERT_TRUE(held);
  EXPECT_TRUE(held->acks.empty()) << "acknowledged before the backup had the entry";
  ASSERT_FALSE(held->replicate.empty());
  // The backup reports the primary's index: the ack goes out.
  ServiceStep later = with_agents(1200, p.agents);
  ReplicaView caught_up = behind;
  caught_up.last_index = p.a.svc.log().last_index();
  later.peers = {caught_up};
  auto released = p.a.svc.step(later);
  ASSERT_TRUE(released);
  ASSERT_EQ(released->acks.size(), 1u);
  EXPECT_EQ(released->acks[0].source, "bridge/laptop");
  EXPECT_EQ(released->acks[0].watermark, 1u);
}

TEST(ReorgService, ABackupWaitingForASnapshotHoldsAcksBackToo) {
  Pair p;
  ReplicaView waiting = p.b.svc.status();
  waiting.needs_snapshot = true;
  waiting.last_index = 100;  // a diverged log's index says nothing
  ServiceStep ev = go_event(1100, p.agents, 1);
  ev.peers = {waiting};
  auto held = p.a.svc.step(ev);
  ASSERT_TRUE(held);
  EXPECT_TRUE(held->acks.empty()) << "acknowledged while the only backup had no usable log";
  EXPECT_TRUE(held->send_snapshot);
  ServiceStep installed = with_agents(1200, p.agents);
  ReplicaView in_step = waiting;
  in_step.needs_snapshot = false;
  in_step.last_index = p.a.svc.log().last_index();
  installed.peers = {in_step};
  auto released = p.a.svc.step(installed);
  ASSERT_TRUE(released);
  ASSERT_EQ(released->acks.size(), 1u);
  EXPECT_EQ(released->acks[0].watermark, 1u);
}

TEST(ReorgService, ABackupThatStaysBehindStopsHoldingAcksBackAfterTheSyncTimeout) {
  Pair p;
  ReplicaView stuck = p.b.svc.status();
  ServiceStep ev = go_event(1100, p.agents, 1);
  ev.peers = {stuck};
  auto first = p.a.svc.step(ev);
  ASSERT_TRUE(first);
  EXPECT_TRUE(first->acks.empty());
  ServiceStep later = with_agents(1100 + 2000, p.agents);  // sync_timeout_ms is 2000 by default
  later.peers = {stuck};
  auto out = p.a.svc.step(later);
  ASSERT_TRUE(out);
  ASSERT_EQ(out->acks.size(), 1u);
  EXPECT_EQ(out->acks[0].watermark, 1u);
  bool logged = false;
  for (const auto& l : out->log) logged = logged || l.find("backup b is not in step") != std::string::npos;
  EXPECT_TRUE(logged);
  // A dead backup holds nothing back at all.
  ReplicaView dead = stuck;
  dead.alive = false;
  ServiceStep ev2 = go_event(3200, p.agents, 2);
  ev2.peers = {dead};
  auto o2 = p.a.svc.step(ev2);
  ASSERT_TRUE(o2);
  ASSERT_EQ(o2->acks.size(), 1u);
  EXPECT_EQ(o2->acks[0].watermark, 2u);
}

TEST(ReorgService, APrimaryThatStepsDownAfterAPartitionResynchronizesFromTheWinnersSnapshot) {
  Replica a{"a", 10};
  Replica b{"b", 5};
  auto agents = std::vector<Agent>{laptop(), robot("r1")};
  boot(a, agents);
  boot(b, agents);
  // Partitioned: each becomes primary and orders different inputs.
  ASSERT_TRUE(a.svc.step(with_agents(1000, agents)));
  ASSERT_TRUE(b.svc.step(with_agents(1000, agents)));
  ASSERT_NE(a.svc.epoch(), b.svc.epoch()) << "two primaries of one term must not share an epoch";
  ASSERT_TRUE(a.svc.step(go_event(1100, agents, 1)));
  ASSERT_TRUE(b.svc.step(go_event(1100, agents, 1)));
  ServiceStep b2 = go_event(1150, agents, 2);
  ASSERT_TRUE(b.svc.step(b2));
  // Healed: a (higher epoch: higher strength in the same term) stays; b steps down.
  ServiceStep healed = with_agents(1200, agents);
  healed.peers = {a.svc.status()};
  auto down = b.svc.step(healed);
  ASSERT_TRUE(down);
  EXPECT_FALSE(down->primary);
  EXPECT_TRUE(b.svc.status().needs_snapshot);
  // Entries alone are not replayed onto a diverged log.
  ServiceStep entries = with_agents(1300, agents);
  entries.peers = {a.svc.status()};
  entries.entries = a.svc.log().entries_after(0);
  ASSERT_TRUE(b.svc.step(entries));
  EXPECT_TRUE(b.svc.status().needs_snapshot);
  // The primary sees the request and sends its snapshot; b installs it and holds a's state.
  ServiceStep at_a = with_agents(1300, agents);
  at_a.peers = {b.svc.status()};
  auto oa = a.svc.step(at_a);
  ASSERT_TRUE(oa);
  EXPECT_TRUE(oa->send_snapshot);
  ServiceStep snap = with_agents(1400, agents);
  snap.peers = {a.svc.status()};
  snap.snapshot = a.svc.log().snapshot();
  snap.snapshot_epoch = a.svc.epoch();
  ASSERT_TRUE(b.svc.step(snap));
  EXPECT_FALSE(b.svc.status().needs_snapshot);
  EXPECT_EQ(b.svc.log().last_index(), a.svc.log().last_index());
  EXPECT_EQ(encode(b.svc.log().control().state()), encode(a.svc.log().control().state()));
  EXPECT_EQ(b.svc.log().watermark("bridge/laptop"), 1u);
  EXPECT_EQ(b.journal.load()->snapshot->last_index, a.svc.log().last_index());
}

TEST(ReorgService, BackupsStillWaitingForASnapshotTakeOverWhenThePrimaryDiesFirst) {
  Pair p;
  Replica c{"c", 3};
  boot(c, p.agents);
  ServiceStep s = with_agents(1100, p.agents);
  s.peers = {p.a.svc.status(), c.svc.status()};
  ASSERT_TRUE(p.b.svc.step(s));
  ASSERT_TRUE(p.b.svc.status().needs_snapshot);
  ServiceStep sc = with_agents(1100, p.agents);
  sc.peers = {p.a.svc.status(), p.b.svc.status()};
  ASSERT_TRUE(c.svc.step(sc));
  ASSERT_TRUE(c.svc.status().needs_snapshot);
  // a dies before it sent a snapshot: after the grace period the better of b and c takes over.
  ReplicaView dead = p.a.svc.status();
  dead.alive = false;
  for (std::int64_t t : {1200, 1800, 2400}) {
    ServiceStep sb = with_agents(t, p.agents);
    sb.peers = {dead, c.svc.status()};
    ASSERT_TRUE(p.b.svc.step(sb));
    ServiceStep sc2 = with_agents(t, p.agents);
    sc2.peers = {dead, p.b.svc.status()};
    ASSERT_TRUE(c.svc.step(sc2));
  }
  EXPECT_TRUE(p.b.svc.primary());
  EXPECT_FALSE(c.svc.primary());
}

TEST(ReorgService, AfterLosingALivePrimaryABackupWaitsTakeoverMsNotTheGracePeriod) {
  Replica b{"b", 5};
  ServiceConfig slow{"c", 3, 1000, 2000, 300};
  MemoryJournal cj;
  ReorgService c{slow, org(), [] {
                   ReplicaLog log{ControlComponent{org()}};
                   EXPECT_TRUE(log.start());
                   return log;
                 }(), cj, 0};
  ReplicaView primary{"a", next_epoch(0, 10), true, 0, 10, true};
  ServiceStep s = with_agents(0, {laptop()});
  s.peers = {primary};
  ASSERT_TRUE(b.svc.step(s));
  ASSERT_TRUE(c.step(s));
  primary.alive = false;
  s.peers = {primary};
  s.now_ms = 100;
  auto ob = b.svc.step(s);
  ASSERT_TRUE(ob);
  EXPECT_TRUE(ob->took_over) << "takeover_ms 0: at once";
  auto oc = c.step(s);
  ASSERT_TRUE(oc);
  EXPECT_FALSE(oc->took_over) << "takeover_ms 300 has not passed";
  s.now_ms = 400;
  auto later = c.step(s);
  ASSERT_TRUE(later);
  EXPECT_TRUE(later->took_over);
}

TEST(ReorgService, AReplicaThatHasSeenNoPrimaryWaitsTheGracePeriod) {
  Replica r{"a", 10};
  auto early = r.svc.step(with_agents(0, {laptop()}));
  ASSERT_TRUE(early);
  auto before = r.svc.step(with_agents(999, {laptop()}));
  ASSERT_TRUE(before);
  EXPECT_FALSE(before->primary);
  auto after = r.svc.step(with_agents(1000, {laptop()}));
  ASSERT_TRUE(after);
  EXPECT_TRUE(after->primary);
}

TEST(ReorgService, NothingIsAcknowledgedWhenTheJournalFails) {
  Replica r{"a", 10};
  boot(r, {laptop()});
  ASSERT_TRUE(r.svc.step(with_agents(1000, {laptop()})));
  r.journal.fail_next_append = true;
  ServiceStep ev = with_agents(1100, {laptop()});
  ev.envelopes = {{"console/op", 1, Decommission{AgentId{"laptop"}}}};
  auto out = r.svc.step(ev);
  EXPECT_FALSE(out);
}

}  // namespace
}  // namespace cadre::reorg
