// Known answers for the reorganizer: each test builds a small organization in code, runs
// reorganize() and checks one behaviour. Every successful result is also checked against
// check_policies, the invariant every answer must satisfy.
#include "cadre/reorg/reorganizer.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace cadre::reorg {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

const GoalClassId kPatrol{"PatrolArea"};
const GoalClassId kInspect{"InspectObject"};
const RoleId kPatroller{"Patroller"};
const RoleId kInspector{"Inspector"};

Role make_role(const RoleId& id, std::vector<std::string> caps, std::map<GoalClassId, double> achieves,
               RcfKind kind = RcfKind::kMean) {
  Role r;
  r.id = id;
  for (auto& c : caps) r.requires_caps.emplace_back(std::move(c));
  r.achieves = std::move(achieves);
  r.rcf = kind;
  return r;
}

Agent make_agent(const std::string& id, const std::map<std::string, double>& possesses,
                 std::vector<AgentTypeId> types = {}) {
  Agent a;
  a.id = AgentId{id};
  a.types = std::move(types);
  for (const auto& [cap, v] : possesses) a.possesses[CapabilityId{cap}] = v;
  return a;
}

GoalToAssign make_goal(std::uint64_t id, const GoalClassId& cls, Params params = {}) {
  return GoalToAssign{.id = GoalId{id}, .cls = cls, .params = std::move(params)};
}

Assignment make_assignment(const std::string& agent, const RoleId& role, std::uint64_t goal) {
  return Assignment{AgentId{agent}, role, GoalId{goal}, 0};
}

// (Not designated initializers: g++ 12 warns about every omitted field.)
ReorgProblem make_problem(const Organization& org, std::vector<Agent> agents = {},
                          std::vector<GoalToAssign> goals = {}, std::vector<Assignment> current = {},
                          ReorgMode mode = ReorgMode::kFull) {
  ReorgProblem p;
  p.org = &org;
  p.agents = std::move(agents);
  p.goals = std::move(goals);
  p.current = std::move(current);
  p.mode = mode;
  return p;
}

// One Patroller role (needs "move", achieves PatrolArea fully); policies at their defaults.
Organization patrol_org() {
  Organization org;
  org.name = "test";
  org.roles.push_back(make_role(kPatroller, {"move"}, {{kPatrol, 1.0}}));
  return org;
}

// Patroller (move) for PatrolArea and Inspector (sense) for InspectObject, both partly for
// the other class.
Organization two_role_org() {
  Organization org;
  org.name = "test";
  org.roles.push_back(make_role(kPatroller, {"move"}, {{kPatrol, 1.0}, {kInspect, 0.5}}));
  org.roles.push_back(make_role(kInspector, {"sense"}, {{kInspect, 1.0}, {kPatrol, 0.5}}));
  return org;
}

ReorgResult solve(const ReorgProblem& problem) {
  auto r = reorganize(problem);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
  if (!r) return {};
  EXPECT_THAT(check_policies(problem, *r), IsEmpty());
  return *r;
}

std::vector<std::string> agents_of(const ReorgResult& r) {
  std::vector<std::string> out;
  for (const auto& a : r.assignments) out.push_back(a.agent.value());
  return out;
}

TEST(Reorganizer, EmptyProblemGivesEmptyResult) {
  const Organization org = patrol_org();
  const ReorgProblem problem = make_problem(org);

  const ReorgResult r = solve(problem);

  EXPECT_THAT(r.assignments, IsEmpty());
  EXPECT_THAT(r.unassignable, IsEmpty());
  EXPECT_EQ(r.oaf, 0);
  EXPECT_EQ(r.moved, 0);
  EXPECT_EQ(r.workload, 0);
  EXPECT_EQ(r.solver, "flow");
}

TEST(Reorganizer, NullOrganizationIsInvalidInput) {
  const ReorgProblem problem{};

  const auto r = reorganize(problem);

  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
}

TEST(Reorganizer, DuplicateAgentIdIsInvalidInput) {
  const Organization org = patrol_org();
  const ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 1.0}}), make_agent("p1", {{"move", 0.5}})});

  const auto r = reorganize(problem);

  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
}

TEST(Reorganizer, SingleCapableAgentGetsSingleGoal) {
  const Organization org = patrol_org();
  const ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 0.8}})}, {make_goal(1, kPatrol)});

  const ReorgResult r = solve(problem);

  ASSERT_EQ(r.assignments.size(), 1U);
  EXPECT_EQ(r.assignments[0], (Assignment{AgentId{"p1"}, kPatroller, GoalId{1}, 800'000}));
  EXPECT_EQ(r.oaf, 800'000);
  EXPECT_EQ(r.workload, 1);
}

TEST(Reorganizer, GoalNoAgentCanPursueIsListedUnassignable) {
  const Organization org = patrol_org();
  const ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 0.0}})}, {make_goal(1, kPatrol), make_goal(2, kInspect)});

  const ReorgResult r = solve(problem);

  EXPECT_THAT(r.assignments, IsEmpty());
  EXPECT_THAT(r.unassignable, ElementsAre(GoalId{1}, GoalId{2}));
}

TEST(Reorganizer, HigherPotentialAgentWins) {
  const Organization org = patrol_org();
  const ReorgProblem problem = make_problem(
      org, {make_agent("p1", {{"move", 0.6}}), make_agent("p2", {{"move", 0.9}})}, {make_goal(1, kPatrol)});

  const ReorgResult r = solve(problem);

  EXPECT_THAT(agents_of(r), ElementsAre("p2"));
  EXPECT_EQ(r.oaf, 900'000);
}

TEST(Reorganizer, AgentUsesItsBestRole) {
  const Organization org = two_role_org();
  // Patroller gives 1.0 * 0.2 for PatrolArea, Inspector 0.5 * 1.0.
  const ReorgProblem problem =
      make_problem(org, {make_agent("a", {{"move", 0.2}, {"sense", 1.0}})}, {make_goal(1, kPatrol)});

  const ReorgResult r = solve(problem);

  ASSERT_EQ(r.assignments.size(), 1U);
  EXPECT_EQ(r.assignments[0].role, kInspector);
  EXPECT_EQ(r.assignments[0].potential, 500'000);
}

TEST(Reorganizer, NewGoalGoesToLeastLoadedOfEqualAgents) {
  const Organization org = patrol_org();
  const ReorgProblem problem = make_problem(
      org, {make_agent("p1", {{"move", 1.0}}), make_agent("p2", {{"move", 1.0}})},
      {make_goal(1, kPatrol), make_goal(2, kPatrol), make_goal(3, kPatrol), make_goal(4, kPatrol)},
      {make_assignment("p1", kPatroller, 1), make_assignment("p1", kPatroller, 2),
       make_assignment("p2", kPatroller, 3)},
      ReorgMode::kPartial);

  const ReorgResult r = solve(problem);

  EXPECT_THAT(agents_of(r), ElementsAre("p1", "p1", "p2", "p2"));
  EXPECT_EQ(r.workload, 8);
}

TEST(Reorganizer, FullReorganizationBalancesEqualAgents) {
  const Organization org = patrol_org();
  ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 1.0}}), make_agent("p2", {{"move", 1.0}}),
                         make_agent("p3", {{"move", 1.0}})});
  for (std::uint64_t g = 1; g <= 7; ++g) problem.goals.push_back(make_goal(g, kPatrol));

  const ReorgResult r = solve(problem);

  EXPECT_EQ(r.assignments.size(), 7U);
  EXPECT_EQ(r.workload, 9 + 4 + 4);  // loads 3, 2, 2
}

TEST(Reorganizer, LoadsStayBalancedFarAboveTheMeanLoad) {
  // Only p1 and p2 can patrol; p3 inspects. The mean load is far below the patrollers' loads,
  // which exercises the workload stage beyond its first guess of the level.
  Organization org = two_role_org();
  org.roles[0].achieves.erase(kInspect);
  org.roles[1].achieves.erase(kPatrol);
  ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 1.0}}), make_agent("p2", {{"move", 1.0}}),
                         make_agent("p3", {{"sense", 1.0}})});
  for (std::uint64_t g = 1; g <= 22; ++g) problem.goals.push_back(make_goal(g, kPatrol));
  for (std::uint64_t g = 23; g <= 25; ++g) problem.goals.push_back(make_goal(g, kInspect));

  const ReorgResult r = solve(problem);

  EXPECT_EQ(r.assignments.size(), 25U);
  EXPECT_EQ(r.workload, 11 * 11 + 11 * 11 + 3 * 3);
}

TEST(Reorganizer, StabilityKeepsCurrentAssignmentWhenAlternativeIsEqual) {
  const Organization org = patrol_org();
  const ReorgProblem problem = make_problem(
      org, {make_agent("p1", {{"move", 1.0}}), make_agent("p2", {{"move", 1.0}})},
      {make_goal(1, kPatrol), make_goal(2, kPatrol)},
      {make_assignment("p1", kPatroller, 1), make_assignment("p1", kPatroller, 2)}, ReorgMode::kFull);

  const ReorgResult r = solve(problem);

  EXPECT_THAT(agents_of(r), ElementsAre("p1", "p1"));
  EXPECT_EQ(r.moved, 0);
}

TEST(Reorganizer, WithoutStabilityWorkloadMayMoveAnAssignment) {
  Organization org = patrol_org();
  org.policies.reorganization.stability = false;
  const ReorgProblem problem = make_problem(
      org, {make_agent("p1", {{"move", 1.0}}), make_agent("p2", {{"move", 1.0}})},
      {make_goal(1, kPatrol), make_goal(2, kPatrol)},
      {make_assignment("p1", kPatroller, 1), make_assignment("p1", kPatroller, 2)}, ReorgMode::kFull);

  const ReorgResult r = solve(problem);

  EXPECT_EQ(r.workload, 2);
  EXPECT_EQ(r.moved, 1);
}

TEST(Reorganizer, StabilityNeverCostsOaf) {
  const Organization org = patrol_org();
  const ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 0.5}}), make_agent("p2", {{"move", 0.500001}})},
                   {make_goal(1, kPatrol)}, {make_assignment("p1", kPatroller, 1)}, ReorgMode::kFull);

  const ReorgResult r = solve(problem);

  EXPECT_THAT(agents_of(r), ElementsAre("p2"));
  EXPECT_EQ(r.oaf, 500'001);
  EXPECT_EQ(r.moved, 1);
}

TEST(Reorganizer, PartialKeepsValidCurrentAssignmentEvenWhenFullWouldImprove) {
  const Organization org = patrol_org();
  ReorgProblem problem =
      make_problem(org, {make_agent("weak", {{"move", 0.3}}), make_agent("strong", {{"move", 0.9}})},
                   {make_goal(1, kPatrol)}, {make_assignment("weak", kPatroller, 1)}, ReorgMode::kPartial);

  const ReorgResult partial = solve(problem);
  problem.mode = ReorgMode::kFull;
  const ReorgResult full = solve(problem);

  EXPECT_THAT(agents_of(partial), ElementsAre("weak"));
  EXPECT_THAT(agents_of(full), ElementsAre("strong"));
}

TEST(Reorganizer, OrphanOfLostAgentIsReassigned) {
  const Organization org = patrol_org();
  const ReorgProblem problem = make_problem(org, {make_agent("p2", {{"move", 0.7}})}, {make_goal(1, kPatrol)},
                                            {make_assignment("p1", kPatroller, 1)}, ReorgMode::kPartial);

  const ReorgResult r = solve(problem);

  EXPECT_THAT(agents_of(r), ElementsAre("p2"));
  EXPECT_EQ(r.moved, 0);  // the lost assignment was no longer valid, so it does not count
}

TEST(Reorganizer, InvalidCurrentAssignmentsAreIgnored) {
  const Organization org = patrol_org();
  const ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 0.7}})}, {make_goal(1, kPatrol)},
                   {make_assignment("p1", RoleId{"NoSuchRole"}, 1), make_assignment("p1", kPatroller, 99)},
                   ReorgMode::kPartial);

  const ReorgResult r = solve(problem);

  ASSERT_EQ(r.assignments.size(), 1U);
  EXPECT_EQ(r.assignments[0].role, kPatroller);
  EXPECT_EQ(r.moved, 0);
}

TEST(Reorganizer, MaxGoalsPerAgentIsRespectedAndOverflowIsUnassignable) {
  Organization org = patrol_org();
  org.policies.assignment.max_goals_per_agent = 2;
  ReorgProblem problem = make_problem(org, {make_agent("p1", {{"move", 1.0}})});
  for (std::uint64_t g = 1; g <= 3; ++g) problem.goals.push_back(make_goal(g, kPatrol));

  const ReorgResult r = solve(problem);

  EXPECT_EQ(r.assignments.size(), 2U);
  EXPECT_THAT(r.unassignable, ElementsAre(GoalId{3}));
}

TEST(Reorganizer, PartialDropsCurrentAssignmentsBeyondNewLimitInGoalOrder) {
  Organization org = patrol_org();
  org.policies.assignment.max_goals_per_agent = 1;
  const ReorgProblem problem = make_problem(
      org, {make_agent("p1", {{"move", 1.0}}), make_agent("p2", {{"move", 0.5}})},
      {make_goal(1, kPatrol), make_goal(2, kPatrol)},
      {make_assignment("p1", kPatroller, 2), make_assignment("p1", kPatroller, 1)}, ReorgMode::kPartial);

  const ReorgResult r = solve(problem);

  EXPECT_THAT(agents_of(r), ElementsAre("p1", "p2"));
  EXPECT_EQ(r.moved, 1);
}

// Two agents equal in everything but a's current goal (kept: a stays a Sentry, b patrols), with
// and without the dives' incumbents, so that the search alone is checked too.
TEST(Reorganizer, OneRoleKeepsTheCurrentRoleOfOneOfTwoEqualAgents) {
  Organization org;
  org.name = "test";
  org.roles.push_back(make_role(kPatroller, {"move"}, {{kPatrol, 1.0}}));        // index 0
  org.roles.push_back(make_role(RoleId{"Sentry"}, {"sense"}, {{kInspect, 1.0}}));  // index 1
  org.policies.assignment.one_role_per_agent = true;
  org.policies.assignment.max_goals_per_agent = 2;
  for (const bool dives : {true, false}) {
    SCOPED_TRACE(dives ? "with dives" : "search alone");
    ReorgProblem problem = make_problem(
        org, {make_agent("a", {{"move", 1.0}, {"sense", 1.0}}), make_agent("b", {{"move", 1.0}, {"sense", 1.0}})},
        {make_goal(1, kInspect), make_goal(2, kPatrol), make_goal(3, kPatrol)},
        {make_assignment("a", RoleId{"Sentry"}, 1)});
    problem.one_role_dives = dives;
    const ReorgResult r = solve(problem);
    EXPECT_EQ(r.oaf, 3'000'000);
    EXPECT_EQ(r.moved, 0);
    EXPECT_EQ(r.gap, 0);
    EXPECT_EQ(agents_of(r), (std::vector<std::string>{"a", "b", "b"}));
  }
}

// Agents that are equal in their capabilities but differ in something else the answer depends
// on must not be treated as interchangeable by the one-role search's symmetry rule (equal
// agents take roles in non-decreasing index order). In each case a must be a Sentry (role
// index 1: two inspections, 0.8 each) and b a Patroller (index 0: the patrol, 1.0) for the
// optimum (oaf 2.6, nothing moved). The root relaxation gives b the patrol and the third
// inspection (two roles), so the search branches; taken for equal, a is branched on first and
// b may then only be a Sentry (2.4, or 2.6 with both current assignments moved). Each case is
// run with and without the dives (the warm start from the current roles would hide a search
// that cannot reach the optimum) and against the exhaustive reference. Leaving the case's
// difference out of the signature in reorganizer_bnb.cpp's symmetry() makes it fail
// (services/reorg/README.md, "One role per agent").
struct UnequalAgentsCase {
  const char* name;
  std::map<std::string, double> possesses_a;
  std::vector<AgentTypeId> types_a;
  std::vector<Assignment> current;
  ReorgMode mode;
  std::vector<GoalPin> pins;
  std::vector<RoleRestriction> restrictions;
};

TEST(Reorganizer, OneRoleNeverTreatsAgentsThatDifferAsInterchangeable) {
  const RoleId sentry{"Sentry"};
  const std::map<std::string, double> capable{{"move", 1.0}, {"sense", 0.8}};
  const std::vector<UnequalAgentsCase> cases = {
      // kFull: a holds an inspection as Sentry, b the patrol as Patroller.
      {.name = "current goals",
       .possesses_a = capable,
       .types_a = {},
       .current = {make_assignment("a", sentry, 1), make_assignment("b", kPatroller, 2)},
       .mode = ReorgMode::kFull,
       .pins = {},
       .restrictions = {}},
      // kPartial: a's inspection is kept, so a is fixed to Sentry.
      {.name = "fixed goals",
       .possesses_a = capable,
       .types_a = {},
       .current = {make_assignment("a", sentry, 1)},
       .mode = ReorgMode::kPartial,
       .pins = {},
       .restrictions = {}},
      // The zone-1 inspections are pinned to a.
      {.name = "pin",
       .possesses_a = capable,
       .types_a = {},
       .current = {},
       .mode = ReorgMode::kFull,
       .pins = {GoalPin{.goal_class = kInspect,
                        .match = {{"zone", Value{std::int64_t{1}}}},
                        .agent = AgentId{"a"},
                        .where = {}}},
       .restrictions = {}},
      // a may not be a Patroller: named, or by its type.
      {.name = "restriction naming the agent",
       .possesses_a = capable,
       .types_a = {},
       .current = {},
       .mode = ReorgMode::kFull,
       .pins = {},
       .restrictions = {RoleRestriction{
           .role = kPatroller, .only = false, .agents = {AgentId{"a"}}, .types = {}, .where = {}}}},
      {.name = "restriction naming the type",
       .possesses_a = capable,
       .types_a = {AgentTypeId{"T0"}},
       .current = {},
       .mode = ReorgMode::kFull,
       .pins = {},
       .restrictions = {RoleRestriction{
           .role = kPatroller, .only = false, .agents = {}, .types = {AgentTypeId{"T0"}}, .where = {}}}},
      // Capabilities: a moves badly (a Patroller at 0.5).
      {.name = "possesses",
       .possesses_a = {{"move", 0.5}, {"sense", 0.8}},
       .types_a = {},
       .current = {},
       .mode = ReorgMode::kFull,
       .pins = {},
       .restrictions = {}},
  };
  for (const UnequalAgentsCase& c : cases) {
    Organization org;
    org.name = "test";
    org.roles.push_back(make_role(kPatroller, {"move"}, {{kPatrol, 1.0}}));  // index 0
    org.roles.push_back(make_role(sentry, {"sense"}, {{kInspect, 1.0}}));    // index 1
    org.policies.assignment.one_role_per_agent = true;
    org.policies.assignment.max_goals_per_agent = 2;
    org.policies.assignment.pins = c.pins;
    org.policies.assignment.role_restrictions = c.restrictions;
    auto zone = [](std::int64_t z) { return Params{{"zone", Value{z}}}; };
    ReorgProblem problem = make_problem(
        org, {make_agent("a", c.possesses_a, c.types_a), make_agent("b", capable, {AgentTypeId{"T1"}})},
        {make_goal(1, kInspect, zone(1)), make_goal(2, kPatrol, zone(0)), make_goal(4, kInspect, zone(1)),
         make_goal(5, kInspect, zone(2))},
        c.current, c.mode);
    const auto reference = reorganize_exhaustive(problem);
    ASSERT_TRUE(reference.has_value()) << reference.error().message;
    for (const bool dives : {true, false}) {
      SCOPED_TRACE(fmt::format("{}, {}", c.name, dives ? "with dives" : "search alone"));
      problem.one_role_dives = dives;
      const ReorgResult r = solve(problem);
      EXPECT_EQ(reference->oaf, 2'600'000);
      EXPECT_EQ(reference->moved, 0);
      EXPECT_EQ(r.oaf, 2'600'000);
      EXPECT_EQ(r.moved, 0);
      EXPECT_EQ(r.workload, reference->workload);
      EXPECT_EQ(r.gap, 0);
      for (const Assignment& as : r.assignments) {
        EXPECT_EQ(as.role.value(), (as.agent == AgentId{"a"} ? sentry : kPatroller).value()) << "goal " << as.goal.value;
      }
    }
  }
}

TEST(Reorganizer, OneRolePerAgentUsesBranchAndBoundAndOneRolePerAgent) {
  Organization org = two_role_org();
  org.policies.assignment.one_role_per_agent = true;
  // Both agents are good at everything; without the policy each could mix roles.
  const ReorgProblem problem = make_problem(
      org,
      {make_agent("a", {{"move", 1.0}, {"sense", 1.0}}), make_agent("b", {{"move", 1.0}, {"sense", 0.9}})},
      {make_goal(1, kPatrol), make_goal(2, kInspect), make_goal(3, kPatrol), make_goal(4, kInspect)});

  const ReorgResult r = solve(problem);

  EXPECT_EQ(r.solver, "bnb");
  EXPECT_EQ(r.gap, 0);
  // Best: one agent patrols both, the other inspects both: 1 + 1 + 1 + 0.9 (b inspects) or
  // 1 + 1 + 1 + 1 with a inspecting and b patrolling.
  EXPECT_EQ(r.oaf, 4'000'000);
  for (const auto& a : r.assignments) {
    EXPECT_EQ(a.role, a.agent.value() == "a" ? kInspector : kPatroller);
  }
}

TEST(Reorganizer, OneRolePerAgentMayChooseWeakerRoleToCoverMoreGoals) {
  Organization org = two_role_org();
  org.policies.assignment.one_role_per_agent = true;
  // A lone agent: Patroller gives 1.0 (patrol) + 0.5 (inspect) = 1.5, Inspector 1.0 + 0.5.
  const ReorgProblem problem = make_problem(org, {make_agent("a", {{"move", 1.0}, {"sense", 0.8}})},
                                            {make_goal(1, kPatrol), make_goal(2, kInspect)});

  const ReorgResult r = solve(problem);

  ASSERT_EQ(r.assignments.size(), 2U);
  EXPECT_EQ(r.assignments[0].role, kPatroller);
  EXPECT_EQ(r.assignments[1].role, kPatroller);
  EXPECT_EQ(r.oaf, 1'500'000);
}

TEST(Reorganizer, OneRolePerAgentKeepsTheCurrentRoleWhenRolesTie) {
  Organization org;
  org.roles.push_back(make_role(RoleId{"A"}, {"move"}, {{kPatrol, 1.0}}));
  org.roles.push_back(make_role(RoleId{"B"}, {"move"}, {{kPatrol, 1.0}}));
  org.policies.assignment.one_role_per_agent = true;
  const ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 1.0}})}, {make_goal(1, kPatrol), make_goal(2, kPatrol)},
                   {make_assignment("p1", RoleId{"B"}, 1)}, ReorgMode::kFull);

  const ReorgResult r = solve(problem);

  ASSERT_EQ(r.assignments.size(), 2U);
  EXPECT_EQ(r.assignments[0].role, RoleId{"B"});
  EXPECT_EQ(r.assignments[1].role, RoleId{"B"});
  EXPECT_EQ(r.moved, 0);
}

TEST(Reorganizer, OneRolePerAgentSpreadsLoadOverAgentsThatNeedARole) {
  // "Any" patrols and inspects; "Patroller" only patrols. The oaf is the same however the
  // patrols are shared, so the least workload decides: loads 2, 2, 1 rather than 5, 0, 0.
  Organization org;
  org.roles.push_back(make_role(RoleId{"Any"}, {"move"}, {{kPatrol, 1.0}, {kInspect, 1.0}}));
  org.roles.push_back(make_role(kPatroller, {"move"}, {{kPatrol, 1.0}}));
  org.policies.assignment.one_role_per_agent = true;
  ReorgProblem problem = make_problem(
      org,
      {make_agent("a", {{"move", 1.0}}), make_agent("b", {{"move", 1.0}}), make_agent("c", {{"move", 1.0}})});
  for (std::uint64_t g = 1; g <= 4; ++g) problem.goals.push_back(make_goal(g, kPatrol));
  problem.goals.push_back(make_goal(5, kInspect));

  const ReorgResult r = solve(problem);

  EXPECT_EQ(r.oaf, 5 * kScoreOne);
  EXPECT_EQ(r.workload, 4 + 4 + 1);
}

TEST(Reorganizer, RoleRestrictionOnlyLetsNamedAgentsPlayTheRole) {
  Organization org = patrol_org();
  org.policies.assignment.role_restrictions.push_back(
      RoleRestriction{.role = kPatroller, .only = true, .agents = {AgentId{"p1"}}, .types = {}, .where = {}});
  const ReorgProblem problem = make_problem(
      org, {make_agent("p1", {{"move", 0.4}}), make_agent("p2", {{"move", 1.0}})}, {make_goal(1, kPatrol)});

  const ReorgResult r = solve(problem);

  EXPECT_THAT(agents_of(r), ElementsAre("p1"));
}

TEST(Reorganizer, RoleRestrictionNeverForbidsTheNamedAgentType) {
  Organization org = patrol_org();
  org.policies.assignment.role_restrictions.push_back(RoleRestriction{
      .role = kPatroller, .only = false, .agents = {}, .types = {AgentTypeId{"Heavy"}}, .where = {}});
  const ReorgProblem problem =
      make_problem(org, {make_agent("h", {{"move", 1.0}}, {AgentTypeId{"Heavy"}})}, {make_goal(1, kPatrol)});

  const ReorgResult r = solve(problem);

  EXPECT_THAT(r.assignments, IsEmpty());
  EXPECT_THAT(r.unassignable, ElementsAre(GoalId{1}));
}

TEST(Reorganizer, PinnedGoalGoesToPinnedAgentEvenIfAnotherIsBetter) {
  Organization org = patrol_org();
  org.policies.assignment.pins.push_back(GoalPin{.goal_class = kPatrol,
                                                 .match = {{"area", Value{std::string{"north"}}}},
                                                 .agent = AgentId{"p1"},
                                                 .where = {}});
  const ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 0.4}}), make_agent("p2", {{"move", 1.0}})},
                   {make_goal(1, kPatrol, {{"area", Value{std::string{"north"}}}}),
                    make_goal(2, kPatrol, {{"area", Value{std::string{"south"}}}}), make_goal(3, kPatrol)});

  const ReorgResult r = solve(problem);

  // Goal 3 has no "area": the pin names a parameter it lacks, so it does not match.
  EXPECT_THAT(agents_of(r), ElementsAre("p1", "p2", "p2"));
}

TEST(Reorganizer, GoalPinnedToLostAgentIsUnassignable) {
  Organization org = patrol_org();
  org.policies.assignment.pins.push_back(
      GoalPin{.goal_class = kPatrol, .match = {}, .agent = AgentId{"gone"}, .where = {}});
  const ReorgProblem problem =
      make_problem(org, {make_agent("p2", {{"move", 1.0}})}, {make_goal(1, kPatrol)});

  const ReorgResult r = solve(problem);

  EXPECT_THAT(r.assignments, IsEmpty());
  EXPECT_THAT(r.unassignable, ElementsAre(GoalId{1}));
}

TEST(Reorganizer, FirstMatchingPinWins) {
  Organization org = patrol_org();
  org.policies.assignment.pins.push_back(
      GoalPin{.goal_class = kPatrol, .match = {}, .agent = AgentId{"p1"}, .where = {}});
  org.policies.assignment.pins.push_back(
      GoalPin{.goal_class = kPatrol, .match = {}, .agent = AgentId{"p2"}, .where = {}});
  const ReorgProblem problem = make_problem(
      org, {make_agent("p1", {{"move", 0.5}}), make_agent("p2", {{"move", 1.0}})}, {make_goal(1, kPatrol)});

  const ReorgResult r = solve(problem);

  EXPECT_THAT(agents_of(r), ElementsAre("p1"));
}

// Inverse distance from the agent's home (its id "x,y" is not used: homes are a table here)
// to the goal's "at" point, times the class potential.
PotentialFunction inverse_distance(std::map<std::string, Point> homes) {
  return PotentialFunction{
      .fn = [homes = std::move(homes)](const Organization& org, const Agent& agent, const Role& role,
                                       const GoalToAssign& goal) -> Score {
        const Point home = homes.at(agent.id.value());
        const Point at = std::get<Point>(goal.params.at("at"));
        const double d = std::hypot(home.x - at.x, home.y - at.y);
        return to_score(to_double(org.potential(agent, role, goal.cls)) / (1.0 + d));
      },
      .depends_on_params = true};
}

TEST(Reorganizer, ParameterDependentPotentialSendsEachGoalToTheNearestAgent) {
  const Organization org = patrol_org();
  ReorgProblem problem =
      make_problem(org, {make_agent("west", {{"move", 1.0}}), make_agent("east", {{"move", 1.0}})},
                   {make_goal(1, kPatrol, {{"at", Value{Point{10, 0}}}}),
                    make_goal(2, kPatrol, {{"at", Value{Point{0, 1}}}})});
  problem.potential = inverse_distance({{"west", Point{0, 0}}, {"east", Point{10, 0}}});

  const ReorgResult r = solve(problem);

  EXPECT_THAT(agents_of(r), ElementsAre("east", "west"));
  EXPECT_EQ(r.oaf, kScoreOne + to_score(1.0 / 2.0));
}

TEST(Reorganizer, ParameterDependentPotentialMatchesExhaustiveSearch) {
  Organization org = patrol_org();
  org.policies.assignment.max_goals_per_agent = 2;
  ReorgProblem problem = make_problem(
      org,
      {make_agent("a", {{"move", 1.0}}), make_agent("b", {{"move", 0.8}}), make_agent("c", {{"move", 0.6}})});
  problem.potential = inverse_distance({{"a", Point{0, 0}}, {"b", Point{5, 5}}, {"c", Point{9, 1}}});
  const Point spots[] = {{1, 1}, {4, 4}, {8, 0}, {2, 7}, {6, 6}, {9, 9}, {0, 5}};
  std::uint64_t id = 1;
  for (const Point& s : spots) problem.goals.push_back(make_goal(id++, kPatrol, {{"at", Value{s}}}));

  const ReorgResult r = solve(problem);
  const auto reference = reorganize_exhaustive(problem);

  ASSERT_TRUE(reference.has_value()) << reference.error().message;
  EXPECT_EQ(r.oaf, reference->oaf);
  EXPECT_EQ(r.workload, reference->workload);
}

TEST(Reorganizer, ShuffledInputsGiveIdenticalResults) {
  Organization org = two_role_org();
  org.policies.assignment.max_goals_per_agent = 3;
  ReorgProblem problem = make_problem(org, {}, {}, {}, ReorgMode::kFull);
  for (int a = 0; a < 6; ++a) {
    problem.agents.push_back(
        make_agent("agent" + std::to_string(a), {{"move", 0.5 + 0.1 * (a % 3)}, {"sense", 0.7}}));
  }
  for (std::uint64_t g = 1; g <= 14; ++g)
    problem.goals.push_back(make_goal(g, g % 3 == 0 ? kInspect : kPatrol));
  for (std::uint64_t g = 1; g <= 14; g += 2) {
    problem.current.push_back(make_assignment("agent" + std::to_string(g % 6), kPatroller, g));
  }
  ReorgProblem shuffled = problem;
  std::mt19937_64 rng(7);
  std::shuffle(shuffled.agents.begin(), shuffled.agents.end(), rng);
  std::shuffle(shuffled.goals.begin(), shuffled.goals.end(), rng);
  std::shuffle(shuffled.current.begin(), shuffled.current.end(), rng);

  const ReorgResult a = solve(problem);
  const ReorgResult b = solve(shuffled);

  EXPECT_EQ(a.assignments, b.assignments);
  EXPECT_EQ(a.unassignable, b.unassignable);
  EXPECT_EQ(a.oaf, b.oaf);
  EXPECT_EQ(a.moved, b.moved);
  EXPECT_EQ(a.workload, b.workload);
}

TEST(Reorganizer, TiedRolesKeepTheCurrentRole) {
  Organization org;
  org.roles.push_back(make_role(RoleId{"A"}, {"move"}, {{kPatrol, 1.0}}));
  org.roles.push_back(make_role(RoleId{"B"}, {"move"}, {{kPatrol, 1.0}}));
  const ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 1.0}})}, {make_goal(1, kPatrol), make_goal(2, kPatrol)},
                   {make_assignment("p1", RoleId{"B"}, 1)}, ReorgMode::kFull);

  const ReorgResult r = solve(problem);

  ASSERT_EQ(r.assignments.size(), 2U);
  EXPECT_EQ(r.assignments[0].role, RoleId{"B"});  // kept
  EXPECT_EQ(r.assignments[1].role, RoleId{"A"});  // new: the smallest id among the best
  EXPECT_EQ(r.moved, 0);
}

TEST(Reorganizer, EqualOafWithFewerGoalsIsPreferredForLowerWorkload) {
  // 0.3 + 0.4 = 0.7: the strong agent alone on goal 1 scores what both agents do with the
  // weak one on goal 1 and the strong one on goal 2, with less workload (1 < 2).
  Organization org;
  org.roles.push_back(make_role(kPatroller, {"move"}, {{kPatrol, 1.0}}));
  org.roles.push_back(make_role(kInspector, {"sense"}, {{kInspect, 1.0}}));
  org.policies.assignment.max_goals_per_agent = 1;
  const ReorgProblem problem = make_problem(
      org, {make_agent("weak", {{"move", 0.3}}), make_agent("strong", {{"move", 0.7}, {"sense", 0.4}})},
      {make_goal(1, kPatrol), make_goal(2, kInspect)});

  const ReorgResult r = solve(problem);
  const auto reference = reorganize_exhaustive(problem);

  ASSERT_TRUE(reference.has_value());
  EXPECT_EQ(r.oaf, 700'000);
  EXPECT_EQ(r.workload, reference->workload);
  EXPECT_EQ(r.workload, 1);
}

struct RcfCase {
  RcfKind kind;
  Score expected;
};

class ReorganizerRcf : public ::testing::TestWithParam<RcfCase> {};

TEST_P(ReorganizerRcf, PotentialFollowsTheRolesRcfKind) {
  Organization org;
  Role role = make_role(kPatroller, {"move", "sense"}, {{kPatrol, 1.0}}, GetParam().kind);
  role.weights = {{CapabilityId{"move"}, 3.0}, {CapabilityId{"sense"}, 1.0}};
  org.roles.push_back(role);
  const ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 0.5}, {"sense", 1.0}})}, {make_goal(1, kPatrol)});

  const ReorgResult r = solve(problem);

  EXPECT_EQ(r.oaf, GetParam().expected);
}

INSTANTIATE_TEST_SUITE_P(Kinds, ReorganizerRcf,
                         ::testing::Values(RcfCase{RcfKind::kMean, 750'000},
                                           RcfCase{RcfKind::kMinimum, 500'000},
                                           RcfCase{RcfKind::kGeometricMean, 707'107},
                                           RcfCase{RcfKind::kWeightedMean, 625'000}));

TEST(Reorganizer, RoleWithZeroRequiredCapabilityCannotBePlayed) {
  const Organization org = two_role_org();
  const ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 1.0}, {"sense", 0.0}})}, {make_goal(1, kInspect)});

  const ReorgResult r = solve(problem);

  ASSERT_EQ(r.assignments.size(), 1U);
  EXPECT_EQ(r.assignments[0].role, kPatroller);  // Inspector has rcf 0 without "sense"
  EXPECT_EQ(r.oaf, 500'000);
}

TEST(Reorganizer, ExhaustiveRefusesTooLargeProblems) {
  const Organization org = patrol_org();
  ReorgProblem problem = make_problem(org);
  for (int a = 0; a < 9; ++a) problem.agents.push_back(make_agent("p" + std::to_string(a), {{"move", 1.0}}));
  for (std::uint64_t g = 1; g <= 8; ++g) problem.goals.push_back(make_goal(g, kPatrol));

  const auto r = reorganize_exhaustive(problem);

  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kTooLarge);
}

TEST(CheckPolicies, ReportsEveryBrokenPolicy) {
  Organization org = patrol_org();
  org.policies.assignment.max_goals_per_agent = 1;
  const ReorgProblem problem =
      make_problem(org, {make_agent("p1", {{"move", 1.0}})}, {make_goal(1, kPatrol), make_goal(2, kPatrol)});
  ReorgResult bad;
  bad.assignments = {Assignment{AgentId{"p1"}, kPatroller, GoalId{1}, kScoreOne},
                     Assignment{AgentId{"p1"}, kPatroller, GoalId{2}, 123},
                     Assignment{AgentId{"ghost"}, kPatroller, GoalId{2}, kScoreOne}};
  bad.oaf = 0;

  const auto v = check_policies(problem, bad);

  // wrong potential, k exceeded, dead agent, wrong oaf, wrong workload
  EXPECT_GE(v.size(), 5U);
}

// ReorgProblem::rebalance (issue 13): a recovered agent takes work back from the one that
// took its goals over, at no loss of oaf, within every assignment policy.
ReorgProblem held_by_a(const Organization& org, std::vector<Agent> agents, int goals, ReorgMode mode) {
  std::vector<GoalToAssign> gs;
  std::vector<Assignment> current;
  for (int i = 1; i <= goals; ++i) {
    gs.push_back(make_goal(static_cast<std::uint64_t>(i), kPatrol, {{"zone", Value{std::int64_t{i}}}}));
    current.push_back(make_assignment("a", kPatroller, static_cast<std::uint64_t>(i)));
  }
  ReorgProblem p = make_problem(org, std::move(agents), std::move(gs), std::move(current), mode);
  p.rebalance = true;
  return p;
}

std::map<std::string, int> load_of(const ReorgResult& r) {
  std::map<std::string, int> out;
  for (const auto& a : r.assignments) ++out[a.agent.value()];
  return out;
}

TEST(ReorganizerRebalance, StabilityAloneKeepsEverythingWithTheHolder) {
  const Organization org = patrol_org();
  ReorgProblem p = held_by_a(org, {make_agent("a", {{"move", 1.0}}), make_agent("b", {{"move", 1.0}})}, 3,
                             ReorgMode::kFull);
  p.rebalance = false;
  EXPECT_EQ(load_of(solve(p)), (std::map<std::string, int>{{"a", 3}}));
}

TEST(ReorganizerRebalance, MovesTheFewestGoalsToBalanceEqualAgents) {
  const Organization org = patrol_org();
  const ReorgProblem p = held_by_a(
      org, {make_agent("a", {{"move", 1.0}}), make_agent("b", {{"move", 1.0}}), make_agent("c", {{"move", 1.0}})}, 7,
      ReorgMode::kFull);
  const ReorgResult r = solve(p);
  EXPECT_EQ(load_of(r), (std::map<std::string, int>{{"a", 3}, {"b", 2}, {"c", 2}}));
  EXPECT_EQ(r.rebalanced, 4);
  EXPECT_EQ(r.moved, 4);
  EXPECT_EQ(r.oaf, 7 * kScoreOne);
  EXPECT_EQ(r.workload, 9 + 4 + 4);
  // The holder keeps its lowest-id goals.
  for (const auto& as : r.assignments) {
    if (as.goal.value <= 3) {
      EXPECT_EQ(as.agent.value(), "a") << "goal " << as.goal.value;
    }
  }
}

TEST(ReorganizerRebalance, LosesAtMostTheToleranceOfPotentialAlsoInPartial) {
  Organization org = patrol_org();
  const ReorgResult weaker =
      solve(held_by_a(org, {make_agent("a", {{"move", 1.0}}), make_agent("b", {{"move", 0.5}})}, 4, ReorgMode::kFull));
  EXPECT_EQ(load_of(weaker), (std::map<std::string, int>{{"a", 4}}));
  EXPECT_EQ(weaker.rebalanced, 0);
  // 0.92 is within the default tolerance (0.1) of 1.0; kPartial rebalances too.
  const ReorgResult near = solve(held_by_a(org, {make_agent("a", {{"move", 1.0}}), make_agent("b", {{"move", 0.92}})},
                                           4, ReorgMode::kPartial));
  EXPECT_EQ(load_of(near), (std::map<std::string, int>{{"a", 2}, {"b", 2}}));
  EXPECT_EQ(near.oaf, 2 * kScoreOne + 2 * 920'000);
  org.policies.reorganization.balance_tolerance = 0.0;
  const ReorgResult exact = solve(held_by_a(org, {make_agent("a", {{"move", 1.0}}), make_agent("b", {{"move", 0.92}})},
                                            4, ReorgMode::kPartial));
  EXPECT_EQ(load_of(exact), (std::map<std::string, int>{{"a", 4}}));
}

TEST(ReorganizerRebalance, KeepsPinsCapacityAndOneRole) {
  Organization org = patrol_org();
  org.policies.assignment.pins = {
      GoalPin{.goal_class = kPatrol, .match = {{"zone", Value{std::int64_t{4}}}}, .agent = AgentId{"a"}, .where = {}}};
  // Goal 4 is pinned to a: it stays, and of the other three two move (a 2, b 1, c 1).
  const ReorgResult pinned = solve(held_by_a(
      org, {make_agent("a", {{"move", 1.0}}), make_agent("b", {{"move", 1.0}}), make_agent("c", {{"move", 1.0}})}, 4,
      ReorgMode::kFull));
  EXPECT_EQ(load_of(pinned), (std::map<std::string, int>{{"a", 2}, {"b", 1}, {"c", 1}}));
  for (const auto& as : pinned.assignments) {
    if (as.goal.value == 4) {
      EXPECT_EQ(as.agent.value(), "a");
    }
  }
  org.policies.assignment.pins.clear();
  org.policies.assignment.max_goals_per_agent = 4;
  const ReorgResult capped = solve(held_by_a(org, {make_agent("a", {{"move", 1.0}}), make_agent("b", {{"move", 1.0}})},
                                             4, ReorgMode::kFull));
  EXPECT_EQ(load_of(capped), (std::map<std::string, int>{{"a", 2}, {"b", 2}}));
  // One role per agent: b already inspects, so it cannot take a patrol as a Patroller, and as an
  // Inspector its potential for a patrol (0.5) is below a's.
  Organization two = two_role_org();
  two.policies.assignment.one_role_per_agent = true;
  ReorgProblem p = held_by_a(two, {make_agent("a", {{"move", 1.0}}), make_agent("b", {{"move", 1.0}, {"sense", 1.0}})},
                             3, ReorgMode::kFull);
  p.goals.push_back(make_goal(10, kInspect));
  p.current.push_back(make_assignment("b", kInspector, 10));
  const ReorgResult one = solve(p);
  EXPECT_EQ(load_of(one), (std::map<std::string, int>{{"a", 3}, {"b", 1}}));
}

}  // namespace
}  // namespace cadre::reorg
