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
  EXPECT_EQ(later->epoch, 1u);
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
  EXPECT_EQ(out->acks[0], (Ack{"bridge/laptop", 1, 1, 0, ""}));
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

TEST(ReorgService, BackupHoldsThePrimarysStateAndTakesOverWithoutLosingAnything) {
  Replica a{"a", 10};
  Replica b{"b", 5};
  auto agents = std::vector<Agent>{laptop(), robot("r1"), robot("r2")};
  boot(a, agents);
  boot(b, agents);
  ServiceStep sa = with_agents(1000, agents);
  sa.peers = {b.svc.status()};
  auto oa = a.svc.step(sa);
  ASSERT_TRUE(oa && oa->primary);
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
  // a dies. b waits the grace period, then takes over in epoch 2 and republishes everything.
  ReplicaView dead = a.svc.status();
  dead.alive = false;
  ServiceStep sb = with_agents(2000, agents);
  sb.peers = {dead};
  ASSERT_TRUE(b.svc.step(sb));
  sb.now_ms = 3000;
  auto took = b.svc.step(sb);
  ASSERT_TRUE(took);
  EXPECT_TRUE(took->took_over);
  EXPECT_EQ(took->epoch, 2u);
  EXPECT_EQ(took->assignments.size(), a.svc.log().control().assignments().size());
  // The laptop resends input 3 (it never saw the ack): acknowledged, not applied twice.
  sb.now_ms = 3100;
  sb.envelopes = {{"bridge/laptop", 3, AppEvent{EventClassId{"go"}, {{"n", std::int64_t{3}}}, GoalId{2}}}};
  auto resent = b.svc.step(sb);
  ASSERT_TRUE(resent);
  ASSERT_EQ(resent->acks.size(), 1u);
  EXPECT_EQ(resent->acks[0].watermark, 3u);
  EXPECT_EQ(resent->acks[0].epoch, 2u);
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
