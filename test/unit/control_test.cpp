// Organizational reasoning: when the Control Component reorganizes, and what it reports.
#include "cadre/reorg/control.hpp"

#include <map>

#include <gtest/gtest.h>

#include "cadre/testing/models.hpp"

namespace cadre::reorg {
namespace {

// Root = AND(Interact, Monitor(area)); Monitor = AND(Divide, Patrol(area_id)); patrol events.
Organization patrol_org() {
  Organization org;
  org.name = "patrol";
  org.goals = testing::ModelBuilder{"Root"}
                  .goal("Root", Decomposition::kAnd, {"Interact", "Monitor"})
                  .leaf("Interact")
                  .goal("Monitor", Decomposition::kAnd, {"Divide", "Patrol"}, {{"zone", ParamType::kString}})
                  .leaf("Divide", {{"zone", ParamType::kString}})
                  .leaf("Patrol", {{"area_id", ParamType::kString}})
                  .event("monitor", {{"zone", ParamType::kString}})
                  .event("patrol", {{"area_id", ParamType::kString}})
                  .trigger("Interact", "Monitor", "monitor")
                  .trigger("Divide", "Patrol", "patrol")
                  .build();
  org.capabilities = {{CapabilityId{"ui"}, "", {}}, {CapabilityId{"move"}, "", {}}};
  org.roles = {
      {RoleId{"Operator"}, {CapabilityId{"ui"}}, {}, {{GoalClassId{"Interact"}, 1.0}, {GoalClassId{"Divide"}, 1.0}}, RcfKind::kMean, "", {}},
      {RoleId{"Patroller"}, {CapabilityId{"move"}}, {}, {{GoalClassId{"Patrol"}, 1.0}}, RcfKind::kMean, "", {}}};
  org.agent_types = {{AgentTypeId{"Laptop"}, {{CapabilityId{"ui"}, 1.0}}, "", {}},
                     {AgentTypeId{"Robot"}, {{CapabilityId{"move"}, 1.0}}, "", {}}};
  org.policies.behavioural = {{"unassignable", "escalate", {}}, {"agent_lost", "log", {}}};
  return org;
}

Agent make(const Organization& org, const std::string& id, const std::string& type) {
  Agent a{AgentId{id}, {AgentTypeId{type}}, {}, {}};
  a.possesses = org.type_possesses(a.types);
  return a;
}

class Control : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(cc_.add_agent(make(cc_.organization(), "laptop", "Laptop")));
    ASSERT_TRUE(cc_.add_agent(make(cc_.organization(), "r1", "Robot")));
    ASSERT_TRUE(cc_.add_agent(make(cc_.organization(), "r2", "Robot")));
    ASSERT_TRUE(cc_.start());
  }
  GoalId leaf(const std::string& cls, const std::string& key = "", const std::string& value = "") const {
    for (GoalId id : cc_.goals().active_leaves()) {
      const GoalInstance* g = cc_.goals().find(id);
      if (g->cls.value() == cls && (key.empty() || std::get<std::string>(g->params.at(key)) == value)) return id;
    }
    ADD_FAILURE() << "no active " << cls;
    return {};
  }
  const Assignment* assignment_of(GoalId g) const {
    for (const auto& a : cc_.assignments()) {
      if (a.goal == g) return &a;
    }
    return nullptr;
  }
  void patrols(int n) {
    ASSERT_TRUE(cc_.apply(AppEvent{EventClassId{"monitor"}, {{"zone", std::string{"z"}}}, leaf("Interact")}));
    for (int i = 0; i < n; ++i) {
      ASSERT_TRUE(cc_.apply(AppEvent{EventClassId{"patrol"}, {{"area_id", std::to_string(i)}}, leaf("Divide")}));
    }
  }
  ControlComponent cc_{patrol_org()};
};

TEST_F(Control, StartAssignsTheInitialGoals) {
  const Assignment* a = assignment_of(leaf("Interact"));
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->agent.value(), "laptop");
  EXPECT_EQ(a->role.value(), "Operator");
}

TEST_F(Control, NewGoalsGoToTheLeastLoadedAbleAgent) {
  patrols(3);
  std::map<std::string, int> load;
  for (const auto& a : cc_.assignments()) ++load[a.agent.value()];
  EXPECT_EQ(load["r1"] + load["r2"], 3);
  EXPECT_LE(std::abs(load["r1"] - load["r2"]), 1);
}

TEST_F(Control, LostAgentsGoalsAreReassignedAndOthersStay) {
  patrols(4);
  std::vector<Assignment> before = cc_.assignments();
  auto r = cc_.apply(AgentLost{AgentId{"r1"}});
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->reorganized);
  EXPECT_EQ(r->mode, StepMode::kPartial);
  for (const auto& a : cc_.assignments()) EXPECT_NE(a.agent.value(), "r1");
  for (const auto& a : before) {
    if (a.agent.value() == "r1") continue;
    EXPECT_NE(std::find(cc_.assignments().begin(), cc_.assignments().end(), a), cc_.assignments().end());
  }
  EXPECT_TRUE(cc_.unassignable().empty());
  ASSERT_FALSE(r->notices.empty());
  EXPECT_EQ(r->notices[0].on, "agent_lost");
}

TEST_F(Control, ABatchChangesTheTreeAtOnceButReorganizesOnceAtFlush) {
  ASSERT_TRUE(cc_.apply(AppEvent{EventClassId{"monitor"}, {{"zone", std::string{"z"}}}, leaf("Interact")}));
  const std::vector<Assignment> before = cc_.assignments();
  const GoalId divide = leaf("Divide");
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(cc_.defer(AppEvent{EventClassId{"patrol"}, {{"area_id", std::to_string(i)}}, divide}));
  }
  // A bad input in the batch is rejected alone, as by apply().
  auto bad = cc_.defer(AgentLost{AgentId{"ghost"}});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("unknown agent 'ghost'"), std::string::npos);
  EXPECT_TRUE(cc_.has_deferred());
  EXPECT_EQ(cc_.goals().active_leaves().size(), before.size() + 4);  // the tree has them now
  EXPECT_EQ(cc_.assignments(), before);                              // the organization not yet
  StepReport r = cc_.flush();
  EXPECT_FALSE(cc_.has_deferred());
  EXPECT_TRUE(r.reorganized);
  EXPECT_EQ(r.goals.added.size(), 4u);
  EXPECT_EQ(r.added.size(), 4u);
  EXPECT_TRUE(cc_.unassignable().empty());
  std::map<std::string, int> load;
  for (const auto& a : cc_.assignments()) ++load[a.agent.value()];
  EXPECT_EQ(load["r1"], 2);
  EXPECT_EQ(load["r2"], 2);
  // Nothing deferred: flush reports nothing and changes nothing.
  const std::vector<Assignment> after = cc_.assignments();
  StepReport none = cc_.flush();
  EXPECT_FALSE(none.reorganized);
  EXPECT_TRUE(none.goals.empty());
  EXPECT_EQ(cc_.assignments(), after);
}

TEST_F(Control, ABatchThatLosesAnAgentAndAddsGoalsPlacesEverythingOnTheSurvivors) {
  patrols(2);
  const GoalId divide = leaf("Divide");
  ASSERT_TRUE(cc_.defer(AppEvent{EventClassId{"patrol"}, {{"area_id", std::string{"x"}}}, divide}));
  ASSERT_TRUE(cc_.defer(AgentLost{AgentId{"r1"}}));
  StepReport r = cc_.flush();
  EXPECT_TRUE(r.reorganized);
  ASSERT_FALSE(r.notices.empty());
  EXPECT_EQ(r.notices[0].on, "agent_lost");
  int on_r2 = 0;
  for (const auto& a : cc_.assignments()) {
    EXPECT_NE(a.agent.value(), "r1");
    if (a.agent.value() == "r2") ++on_r2;
  }
  EXPECT_EQ(on_r2, 3);
  EXPECT_TRUE(cc_.unassignable().empty());
}

TEST_F(Control, GoalNobodyCanPursueIsReportedAndEscalatedNotDropped) {
  patrols(1);
  ASSERT_TRUE(cc_.apply(AgentLost{AgentId{"r1"}}));
  auto r = cc_.apply(AgentLost{AgentId{"r2"}});
  ASSERT_TRUE(r);
  ASSERT_EQ(r->unassignable.size(), 1u);
  EXPECT_EQ(r->unassignable[0], leaf("Patrol"));
  const bool escalated = std::any_of(r->notices.begin(), r->notices.end(), [](const Notice& n) {
    return n.on == "unassignable" && n.action == "escalate";
  });
  EXPECT_TRUE(escalated);
  // When a robot comes back, the goal is placed again.
  auto back = cc_.apply(AgentJoined{make(cc_.organization(), "r2", "Robot")});
  ASSERT_TRUE(back);
  EXPECT_TRUE(back->unassignable.empty());
  EXPECT_EQ(assignment_of(leaf("Patrol"))->agent.value(), "r2");
}

TEST_F(Control, PossessesDropToZeroOrphansTheAgentsAssignments) {
  patrols(2);
  auto r = cc_.apply(PossessesChanged{AgentId{"r1"}, CapabilityId{"move"}, 0.0});
  ASSERT_TRUE(r);
  for (const auto& a : cc_.assignments()) EXPECT_NE(a.agent.value(), "r1");
  EXPECT_EQ(cc_.assignments().size(), 4u);  // Interact, Divide, 2 patrols
}

TEST_F(Control, PossessesDegradeBelowThresholdMovesTheGoalWhenSomeoneIsBetter) {
  ControlComponent cc{[] {
    Organization org = patrol_org();
    org.policies.reorganization.degrade_threshold = 0.8;
    return org;
  }()};
  ASSERT_TRUE(cc.add_agent(make(cc.organization(), "laptop", "Laptop")));
  ASSERT_TRUE(cc.add_agent(make(cc.organization(), "r1", "Robot")));
  ASSERT_TRUE(cc.start());
  GoalId interact = cc.goals().active_leaves()[0];
  ASSERT_TRUE(cc.apply(AppEvent{EventClassId{"monitor"}, {{"zone", std::string{"z"}}}, interact}));
  GoalId divide{};
  for (GoalId id : cc.goals().active_leaves()) {
    if (cc.goals().find(id)->cls.value() == "Divide") divide = id;
  }
  ASSERT_TRUE(cc.apply(AppEvent{EventClassId{"patrol"}, {{"area_id", std::string{"A"}}}, divide}));
  ASSERT_TRUE(cc.apply(AgentJoined{make(cc.organization(), "r2", "Robot")}));
  auto r = cc.apply(PossessesChanged{AgentId{"r1"}, CapabilityId{"move"}, 0.5});  // 0.5 < 0.8 x 1.0
  ASSERT_TRUE(r);
  ASSERT_EQ(r->added.size(), 1u);
  EXPECT_EQ(r->added[0].agent.value(), "r2");
}

TEST(ControlPolicies, BehaviouralPolicyOnAnEventClassFiresWhenTheEventOccurs) {
  Organization org = patrol_org();
  org.policies.behavioural.push_back({"monitor", "escalate", {}});
  ControlComponent cc{org};
  ASSERT_TRUE(cc.add_agent(make(cc.organization(), "laptop", "Laptop")));
  ASSERT_TRUE(cc.start());
  auto r = cc.apply(AppEvent{EventClassId{"monitor"}, {{"zone", std::string{"z"}}}, GoalId{2}});
  ASSERT_TRUE(r);
  ASSERT_FALSE(r->notices.empty());
  EXPECT_EQ(r->notices[0].on, "monitor");
  EXPECT_EQ(r->notices[0].action, "escalate");
}

TEST_F(Control, AchievedGoalIsWithdrawn) {
  patrols(1);
  GoalId divide = leaf("Divide");
  auto r = cc_.apply(GoalAchieved{divide});
  ASSERT_TRUE(r);
  ASSERT_EQ(r->withdrawn.size(), 1u);
  EXPECT_EQ(r->withdrawn[0].goal, divide);
  EXPECT_EQ(assignment_of(divide), nullptr);
}

TEST_F(Control, DecommissionAndReadmitAnAgent) {
  patrols(2);
  ASSERT_TRUE(cc_.apply(Decommission{AgentId{"r1"}}));
  for (const auto& a : cc_.assignments()) EXPECT_NE(a.agent.value(), "r1");
  EXPECT_FALSE(cc_.apply(Decommission{AgentId{"r1"}}));
  ASSERT_TRUE(cc_.apply(Readmit{AgentId{"r1"}}));
  EXPECT_TRUE(cc_.agents().at(AgentId{"r1"}).available());
}

TEST_F(Control, PinnedGoalMovesToItsAgentAndForbiddenRoleIsLeft) {
  patrols(2);
  GoalId p0 = leaf("Patrol", "area_id", "0");
  const std::string other = assignment_of(p0)->agent.value() == "r1" ? "r2" : "r1";
  ASSERT_TRUE(cc_.apply(PinGoal{p0, AgentId{other}}));
  EXPECT_EQ(assignment_of(p0)->agent.value(), other);
  ASSERT_TRUE(cc_.apply(ForbidRole{RoleId{"Patroller"}, AgentId{other}}));
  EXPECT_EQ(assignment_of(p0), nullptr);  // pinned to an agent that may not play the role
  ASSERT_TRUE(cc_.apply(UnpinGoal{p0}));
  ASSERT_NE(assignment_of(p0), nullptr);
  EXPECT_NE(assignment_of(p0)->agent.value(), other);
  ASSERT_TRUE(cc_.apply(AllowRole{RoleId{"Patroller"}, AgentId{other}}));
  EXPECT_FALSE(cc_.apply(AllowRole{RoleId{"Patroller"}, AgentId{other}}));
}

// Goals per agent, for the workload tests.
std::map<std::string, int> loads(const ControlComponent& cc) {
  std::map<std::string, int> out;
  for (const auto& a : cc.assignments()) ++out[a.agent.value()];
  return out;
}

// Issue 13: a patroller that comes back (its bridge restarted, its camera sees again) got none
// of its strips back: stability kept them with the one that took them over, even after the
// operator's `reorganize full`. Under least_workload a recovery rebalances.
TEST_F(Control, AReturningAgentGetsWorkBackFromTheOneThatTookItOver) {
  ASSERT_TRUE(cc_.apply(AgentJoined{make(cc_.organization(), "r3", "Robot")}));
  patrols(3);
  EXPECT_EQ(loads(cc_), (std::map<std::string, int>{{"laptop", 2}, {"r1", 1}, {"r2", 1}, {"r3", 1}}));
  ASSERT_TRUE(cc_.apply(AgentLost{AgentId{"r2"}}));
  ASSERT_TRUE(cc_.apply(AgentLost{AgentId{"r3"}}));
  EXPECT_EQ(loads(cc_)["r1"], 3);
  const auto kept = cc_.assignments();
  auto back = cc_.apply(AgentJoined{make(cc_.organization(), "r2", "Robot")});
  ASSERT_TRUE(back);
  EXPECT_EQ(back->mode, StepMode::kPartial);  // on_change: not a full one, see below
  EXPECT_EQ(back->rebalanced, 1);
  EXPECT_EQ(loads(cc_)["r1"], 2);
  EXPECT_EQ(loads(cc_)["r2"], 1);
  // Only the moved goal changed hands: the two r1 keeps are where they were.
  ASSERT_EQ(back->added.size(), 1U);
  EXPECT_EQ(back->added[0].agent.value(), "r2");
  for (const auto& a : cc_.assignments()) {
    if (a.agent.value() != "r2") {
      EXPECT_NE(std::find(kept.begin(), kept.end(), a), kept.end());
    }
  }
  ASSERT_TRUE(cc_.apply(AgentJoined{make(cc_.organization(), "r3", "Robot")}));
  EXPECT_EQ(loads(cc_), (std::map<std::string, int>{{"laptop", 2}, {"r1", 1}, {"r2", 1}, {"r3", 1}}));
  EXPECT_EQ(cc_.oaf(), 5 * kScoreOne);
}

TEST_F(Control, ARecoveredCapabilityTakesWorkBack) {
  ASSERT_TRUE(cc_.apply(AgentJoined{make(cc_.organization(), "r3", "Robot")}));
  patrols(3);
  ASSERT_TRUE(cc_.apply(PossessesChanged{AgentId{"r2"}, CapabilityId{"move"}, 0.0}));  // camera black
  ASSERT_TRUE(cc_.apply(AgentLost{AgentId{"r3"}}));
  EXPECT_EQ(loads(cc_)["r1"], 3);
  EXPECT_EQ(loads(cc_).count("r2"), 0U);
  auto r = cc_.apply(PossessesChanged{AgentId{"r2"}, CapabilityId{"move"}, 1.0});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->rebalanced, 1);
  EXPECT_EQ(loads(cc_)["r1"], 2);
  EXPECT_EQ(loads(cc_)["r2"], 1);
  // And the returning r3 takes one more.
  ASSERT_TRUE(cc_.apply(AgentJoined{make(cc_.organization(), "r3", "Robot")}));
  EXPECT_EQ(loads(cc_)["r1"], 1);
}

TEST_F(Control, AnAgentAtALowerPotentialGetsNothingByRebalancing) {
  patrols(2);
  ASSERT_TRUE(cc_.apply(AgentLost{AgentId{"r2"}}));
  EXPECT_EQ(loads(cc_)["r1"], 2);
  Agent weak = make(cc_.organization(), "r2", "Robot");
  weak.possesses[CapabilityId{"move"}] = 0.5;  // below balance_tolerance (0.1) of r1's 1.0
  auto r = cc_.apply(AgentJoined{weak});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->rebalanced, 0);
  EXPECT_EQ(loads(cc_)["r1"], 2);
  EXPECT_EQ(cc_.oaf(), 4 * kScoreOne);
}

// Sensor health differs a little between equal robots: a recovery within balance_tolerance
// still takes work back, and it is no full reorganization (which would hand every patrol to the
// robot whose camera scores highest).
TEST_F(Control, ARecoveryWithinTheToleranceRebalancesWithoutAFullReorganization) {
  ASSERT_TRUE(cc_.apply(AgentJoined{make(cc_.organization(), "r3", "Robot")}));
  patrols(3);
  ASSERT_TRUE(cc_.apply(PossessesChanged{AgentId{"r1"}, CapabilityId{"move"}, 0.93}));
  ASSERT_TRUE(cc_.apply(AgentLost{AgentId{"r3"}}));
  ASSERT_TRUE(cc_.apply(PossessesChanged{AgentId{"r2"}, CapabilityId{"move"}, 0.0}));
  EXPECT_EQ(loads(cc_)["r1"], 3);
  Agent back = make(cc_.organization(), "r3", "Robot");
  back.possesses[CapabilityId{"move"}] = 0.9;  // >= 0.9 x 0.93
  auto r = cc_.apply(AgentJoined{back});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->mode, StepMode::kPartial);
  EXPECT_EQ(loads(cc_)["r1"], 2);
  EXPECT_EQ(loads(cc_)["r3"], 1);
  // r2's camera comes back better than both: it takes one, r1 keeps one (no full move).
  r = cc_.apply(PossessesChanged{AgentId{"r2"}, CapabilityId{"move"}, 1.0});
  ASSERT_TRUE(r);
  EXPECT_EQ(loads(cc_), (std::map<std::string, int>{{"laptop", 2}, {"r1", 1}, {"r2", 1}, {"r3", 1}}));
}

TEST_F(Control, TheOperatorsFullReorganizationBalancesTheWorkload) {
  patrols(4);
  // Every patrol pinned to r1, then unpinned: r1 holds all four and nothing recovered.
  std::vector<GoalId> patrol_goals;
  for (GoalId id : cc_.goals().active_leaves()) {
    if (cc_.goals().find(id)->cls.value() == "Patrol") patrol_goals.push_back(id);
  }
  ASSERT_EQ(patrol_goals.size(), 4U);
  for (GoalId g : patrol_goals) ASSERT_TRUE(cc_.apply(PinGoal{g, AgentId{"r1"}}));
  for (GoalId g : patrol_goals) ASSERT_TRUE(cc_.apply(UnpinGoal{g}));
  EXPECT_EQ(loads(cc_)["r1"], 4);
  auto partial = cc_.apply(Reorganize{ReorgMode::kPartial});
  ASSERT_TRUE(partial);
  EXPECT_EQ(loads(cc_)["r1"], 4);  // partial keeps every valid assignment
  auto full = cc_.apply(Reorganize{ReorgMode::kFull});
  ASSERT_TRUE(full);
  EXPECT_EQ(full->rebalanced, 2);
  EXPECT_EQ(loads(cc_)["r1"], 2);
  EXPECT_EQ(loads(cc_)["r2"], 2);
}

TEST(ControlPolicies, WithoutLeastWorkloadARecoveredAgentGetsNothingBack) {
  Organization org = patrol_org();
  org.policies.reorganization.least_workload = false;
  ControlComponent cc{org};
  ASSERT_TRUE(cc.add_agent(make(org, "laptop", "Laptop")));
  ASSERT_TRUE(cc.add_agent(make(org, "r1", "Robot")));
  ASSERT_TRUE(cc.add_agent(make(org, "r2", "Robot")));
  ASSERT_TRUE(cc.start());
  GoalId interact = cc.goals().active_leaves().front();
  ASSERT_TRUE(cc.apply(AppEvent{EventClassId{"monitor"}, {{"zone", std::string{"z"}}}, interact}));
  ASSERT_TRUE(cc.apply(AgentLost{AgentId{"r2"}}));
  GoalId divide{};
  for (GoalId id : cc.goals().active_leaves()) {
    if (cc.goals().find(id)->cls.value() == "Divide") divide = id;
  }
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(cc.apply(AppEvent{EventClassId{"patrol"}, {{"area_id", std::to_string(i)}}, divide}));
  }
  EXPECT_EQ(loads(cc)["r1"], 2);
  auto r = cc.apply(AgentJoined{make(org, "r2", "Robot")});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->rebalanced, 0);
  EXPECT_EQ(loads(cc)["r1"], 2);
}

TEST_F(Control, RejectedInputChangesNothing) {
  patrols(1);
  const auto before = cc_.assignments();
  const auto goals_before = cc_.goals().instances().size();
  EXPECT_FALSE(cc_.apply(AgentLost{AgentId{"ghost"}}));
  EXPECT_FALSE(cc_.apply(PossessesChanged{AgentId{"r1"}, CapabilityId{"move"}, 1.5}));
  EXPECT_FALSE(cc_.apply(PossessesChanged{AgentId{"r1"}, CapabilityId{"fly"}, 0.5}));
  EXPECT_FALSE(cc_.apply(AppEvent{EventClassId{"patrol"}, {}, leaf("Divide")}));
  EXPECT_FALSE(cc_.apply(GoalAchieved{GoalId{999}}));
  EXPECT_EQ(cc_.assignments(), before);
  EXPECT_EQ(cc_.goals().instances().size(), goals_before);
}

TEST(ControlSetup, AgentsMustBeUniqueAndOfKnownTypes) {
  ControlComponent cc{patrol_org()};
  ASSERT_TRUE(cc.add_agent(make(cc.organization(), "r1", "Robot")));
  EXPECT_FALSE(cc.add_agent(make(cc.organization(), "r1", "Robot")));
  EXPECT_FALSE(cc.add_agent(Agent{AgentId{"x"}, {AgentTypeId{"Submarine"}}, {}, {}}));
  EXPECT_FALSE(cc.apply(AgentLost{AgentId{"r1"}}));  // before start
}

TEST(ControlDeterminism, SameInputsGiveSameAssignmentsOnEveryReplica) {
  auto run = [] {
    ControlComponent cc{patrol_org()};
    EXPECT_TRUE(cc.add_agent(make(cc.organization(), "laptop", "Laptop")));
    for (int i = 0; i < 5; ++i) EXPECT_TRUE(cc.add_agent(make(cc.organization(), "r" + std::to_string(i), "Robot")));
    EXPECT_TRUE(cc.start());
    EXPECT_TRUE(cc.apply(AppEvent{EventClassId{"monitor"}, {{"zone", std::string{"z"}}}, GoalId{2}}));
    for (int i = 0; i < 12; ++i) {
      EXPECT_TRUE(cc.apply(AppEvent{EventClassId{"patrol"}, {{"area_id", std::to_string(i)}}, GoalId{4}}));
    }
    EXPECT_TRUE(cc.apply(AgentLost{AgentId{"r2"}}));
    return cc.assignments();
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace cadre::reorg
