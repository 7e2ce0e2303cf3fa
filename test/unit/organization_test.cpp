// OMACS functions: possesses, rcf (each kind), potential, restrictions, validation.
#include "cadre/reorg/organization.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "cadre/testing/models.hpp"

namespace cadre::reorg {
namespace {

Organization small_org(RcfKind kind) {
  Organization org;
  org.goals = testing::ModelBuilder{"Root"}.goal("Root", Decomposition::kAnd, {"Patrol"}).leaf("Patrol").build();
  org.capabilities = {{CapabilityId{"move"}, "", {}}, {CapabilityId{"see"}, "", {}}, {CapabilityId{"talk"}, "", {}}};
  Role r;
  r.id = RoleId{"Patroller"};
  r.requires_caps = {CapabilityId{"move"}, CapabilityId{"see"}};
  r.achieves = {{GoalClassId{"Patrol"}, 0.5}};
  r.rcf = kind;
  r.weights = {{CapabilityId{"move"}, 3.0}};
  org.roles.push_back(r);
  org.agent_types = {{AgentTypeId{"Rover"}, {{CapabilityId{"move"}, 0.8}, {CapabilityId{"see"}, 0.2}}, "", {}},
                     {AgentTypeId{"Eye"}, {{CapabilityId{"see"}, 0.9}}, "", {}}};
  return org;
}

Agent agent(const Organization& org, std::vector<AgentTypeId> types) {
  Agent a{AgentId{"a"}, std::move(types), {}, {}};
  a.possesses = org.type_possesses(a.types);
  return a;
}

TEST(Omacs, DefaultRcfIsTheMeanOfRequiredPossesses) {
  Organization org = small_org(RcfKind::kMean);
  Agent a = agent(org, {AgentTypeId{"Rover"}});
  EXPECT_DOUBLE_EQ(org.rcf(a, org.roles[0]), 0.5);
  EXPECT_EQ(org.potential(a, org.roles[0], GoalClassId{"Patrol"}), to_score(0.25));
}

TEST(Omacs, RcfIsZeroWhenAnyRequiredCapabilityIsZeroForEveryKind) {
  for (RcfKind k : {RcfKind::kMean, RcfKind::kMinimum, RcfKind::kGeometricMean, RcfKind::kWeightedMean}) {
    Organization org = small_org(k);
    Agent a = agent(org, {AgentTypeId{"Eye"}});  // no `move`
    EXPECT_EQ(org.rcf(a, org.roles[0]), 0.0) << to_string(k);
    EXPECT_EQ(org.potential(a, org.roles[0], GoalClassId{"Patrol"}), 0);
  }
}

TEST(Omacs, OtherRcfKindsGiveTheirKnownValues) {
  Agent a = agent(small_org(RcfKind::kMean), {AgentTypeId{"Rover"}});
  EXPECT_DOUBLE_EQ(small_org(RcfKind::kMinimum).rcf(a, small_org(RcfKind::kMinimum).roles[0]), 0.2);
  Organization geo = small_org(RcfKind::kGeometricMean);
  EXPECT_NEAR(geo.rcf(a, geo.roles[0]), std::sqrt(0.8 * 0.2), 1e-12);
  Organization w = small_org(RcfKind::kWeightedMean);
  EXPECT_NEAR(w.rcf(a, w.roles[0]), (3 * 0.8 + 1 * 0.2) / 4.0, 1e-12);
}

TEST(Omacs, AgentOfSeveralTypesPossessesTheBestOfEach) {
  Organization org = small_org(RcfKind::kMean);
  Agent a = agent(org, {AgentTypeId{"Rover"}, AgentTypeId{"Eye"}});
  EXPECT_DOUBLE_EQ(a.possesses.at(CapabilityId{"see"}), 0.9);
  EXPECT_DOUBLE_EQ(a.possesses.at(CapabilityId{"move"}), 0.8);
}

TEST(Omacs, RoleRestrictionsForbidOrLimitWhoPlaysARole) {
  Organization org = small_org(RcfKind::kMean);
  Agent a = agent(org, {AgentTypeId{"Rover"}});
  org.policies.assignment.role_restrictions.push_back({RoleId{"Patroller"}, false, {AgentId{"a"}}, {}, {}});
  EXPECT_FALSE(org.may_play(a, RoleId{"Patroller"}));
  EXPECT_EQ(org.potential(a, org.roles[0], GoalClassId{"Patrol"}), 0);
  org.policies.assignment.role_restrictions = {{RoleId{"Patroller"}, true, {}, {AgentTypeId{"Eye"}}, {}}};
  EXPECT_FALSE(org.may_play(a, RoleId{"Patroller"}));
  a.types.push_back(AgentTypeId{"Eye"});
  EXPECT_TRUE(org.may_play(a, RoleId{"Patroller"}));
}

TEST(Omacs, ScoresAreFixedPointAndClamped) {
  EXPECT_EQ(to_score(0.25), 250'000);
  EXPECT_EQ(to_score(1.5), kScoreOne);
  EXPECT_EQ(to_score(-1.0), 0);
  EXPECT_EQ(to_score(std::nan("")), 0);
  EXPECT_EQ(format_score(to_score(0.5)), "0.500000");
}

TEST(OmacsValidate, BadReferencesAndRangesAreErrors) {
  Organization org = small_org(RcfKind::kMean);
  org.roles[0].requires_caps.emplace_back("fly");
  org.roles[0].achieves[GoalClassId{"Root"}] = 1.0;
  org.agent_types[0].possesses[CapabilityId{"move"}] = 1.5;
  std::vector<std::string> errors;
  for (const auto& d : validate(org)) {
    if (d.severity == Diagnostic::Severity::kError) errors.push_back(d.message);
  }
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_NE(errors[0].find("unknown capability 'fly'"), std::string::npos);
  EXPECT_NE(errors[1].find("not a leaf goal"), std::string::npos);
  EXPECT_NE(errors[2].find("outside [0, 1]"), std::string::npos);
}

TEST(OmacsValidate, LeafGoalThatNoRoleAchievesIsAWarning) {
  Organization org = small_org(RcfKind::kMean);
  org.roles[0].achieves.clear();
  auto d = validate(org);
  EXPECT_FALSE(has_errors(d));
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].message.find("achieved by no role"), std::string::npos);
}

}  // namespace
}  // namespace cadre::reorg
