// JSON codec of inputs and state: exact round trips; bad documents are errors, never crashes.
#include "cadre/reorg/codec.hpp"

#include <gtest/gtest.h>

#include "cadre/testing/models.hpp"

namespace cadre::reorg {
namespace {

Organization tiny_org() {
  Organization org;
  org.goals = testing::ModelBuilder{"Root"}
                  .goal("Root", Decomposition::kAnd, {"Watch", "Go"})
                  .leaf("Watch")
                  .leaf("Go", {{"where", ParamType::kPoint}, {"n", ParamType::kInt}})
                  .event("go", {{"where", ParamType::kPoint}, {"n", ParamType::kInt}})
                  .trigger("Watch", "Go", "go")
                  .build();
  org.capabilities = {{CapabilityId{"move"}, "", {}}};
  org.roles = {{RoleId{"Mover"}, {CapabilityId{"move"}}, {}, {{GoalClassId{"Go"}, 1.0}, {GoalClassId{"Watch"}, 0.5}}, RcfKind::kMean, "", {}}};
  org.agent_types = {{AgentTypeId{"Robot"}, {{CapabilityId{"move"}, 1.0}}, "", {}}};
  return org;
}

TEST(Codec, EveryInputKindRoundTrips) {
  const std::vector<Input> inputs{
      AppEvent{EventClassId{"go"}, {{"where", Point{1.5, -2}}, {"n", std::int64_t{3}}}, GoalId{7}},
      GoalAchieved{GoalId{1}},
      GoalFailed{GoalId{2}},
      AgentJoined{Agent{AgentId{"r"}, {AgentTypeId{"Robot"}}, {{CapabilityId{"move"}, 0.25}}, {}}},
      AgentLost{AgentId{"r"}},
      PossessesChanged{AgentId{"r"}, CapabilityId{"move"}, 0.5},
      Decommission{AgentId{"r"}},
      Readmit{AgentId{"r"}},
      PinGoal{GoalId{3}, AgentId{"r"}},
      UnpinGoal{GoalId{3}},
      ForbidRole{RoleId{"Mover"}, AgentId{"r"}},
      AllowRole{RoleId{"Mover"}, AgentId{"r"}},
      Reorganize{ReorgMode::kPartial}};
  for (const auto& in : inputs) {
    auto back = decode_input(nlohmann::json::parse(encode(in).dump()));
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(encode(*back), encode(in)) << describe(in);
    EXPECT_EQ(describe(*back), describe(in));
  }
}

TEST(Codec, ValuesKeepTheirTypes) {
  for (const Value& v : {Value{true}, Value{std::int64_t{-4}}, Value{0.125}, Value{std::string{"A"}},
                         Value{Point{1, 2}}, Value{Polygon{{0, 0}, {1, 0}, {1, 1}}}}) {
    auto back = decode_value(encode(v));
    ASSERT_TRUE(back);
    EXPECT_EQ(*back, v);
  }
}

TEST(Codec, StateRoundTripsAndTheRestoredComponentBehavesTheSame) {
  ControlComponent a{tiny_org()};
  ASSERT_TRUE(a.add_agent(Agent{AgentId{"r1"}, {AgentTypeId{"Robot"}}, {{CapabilityId{"move"}, 1.0}}, {}}));
  ASSERT_TRUE(a.add_agent(Agent{AgentId{"r2"}, {AgentTypeId{"Robot"}}, {{CapabilityId{"move"}, 0.5}}, {}}));
  ASSERT_TRUE(a.start());
  ASSERT_TRUE(a.apply(AppEvent{EventClassId{"go"}, {{"where", Point{1, 1}}, {"n", std::int64_t{1}}}, GoalId{2}}));
  ASSERT_TRUE(a.apply(ForbidRole{RoleId{"Mover"}, AgentId{"r2"}}));
  auto state = decode_state(nlohmann::json::parse(encode(a.state()).dump()));
  ASSERT_TRUE(state) << state.error().message;
  auto b = ControlComponent::restore(tiny_org(), *state);
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_EQ(encode(b->state()), encode(a.state()));
  const Input next = AppEvent{EventClassId{"go"}, {{"where", Point{2, 2}}, {"n", std::int64_t{2}}}, GoalId{2}};
  auto ra = a.apply(next);
  auto rb = b->apply(next);
  ASSERT_TRUE(ra && rb);
  EXPECT_EQ(a.assignments(), b->assignments());
  EXPECT_EQ(encode(b->state()), encode(a.state()));
}

TEST(Codec, BadDocumentsAreErrorsThatNameTheProblem) {
  using nlohmann::json;
  EXPECT_FALSE(decode_input(json::array()));
  EXPECT_FALSE(decode_input(json{{"kind", "explode"}}));
  auto missing = decode_input(json{{"kind", "achieved"}});
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("missing key 'goal'"), std::string::npos);
  EXPECT_FALSE(decode_input(json{{"kind", "achieved"}, {"goal", -1}}));
  EXPECT_FALSE(decode_input(json{{"kind", "possesses"}, {"agent", "r"}, {"capability", "c"}, {"value", "x"}}));
  EXPECT_FALSE(decode_agent(json{{"id", "r"}, {"types", json::array()}, {"possesses", {{"move", 1.5}}}}));
  EXPECT_FALSE(decode_value(json{{"point", json::array({1})}}));
  EXPECT_FALSE(decode_value(json{{"int", 1}, {"real", 2}}));
  EXPECT_FALSE(decode_state(json::object()));
  EXPECT_FALSE(decode_goal(json{{"id", 1}, {"class", "X"}, {"params", json::object()}, {"parent", nullptr},
                                {"children", json::array()}, {"state", "sleeping"}}));
}

TEST(Codec, RestoreRejectsAStateThatDoesNotFitTheOrganization) {
  ControlState s;
  s.goals = {{GoalId{1}, GoalClassId{"Nope"}, {}, std::nullopt, {}, GoalState::kActive}};
  s.next_goal_id = GoalId{2};
  EXPECT_FALSE(ControlComponent::restore(tiny_org(), s));
  s.goals = {{GoalId{1}, GoalClassId{"Root"}, {}, std::nullopt, {}, GoalState::kActive}};
  s.assignments = {{AgentId{"ghost"}, RoleId{"Mover"}, GoalId{1}, 1}};
  EXPECT_FALSE(ControlComponent::restore(tiny_org(), s));
}

}  // namespace
}  // namespace cadre::reorg
