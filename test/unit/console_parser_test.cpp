// The console's command parser (operator_console/core command.hpp) and its planning against
// the model (plan): what is accepted, and the one-line errors for what is not.
#include <gtest/gtest.h>

#include "cadre/console/command.hpp"
#include "cadre/console/model.hpp"
#include "console_test_vocabulary.hpp"

namespace {

using namespace cadre::console;
using cadre::reorg::Point;
using cadre::console::test_support::console_vocabulary;

Command ok(std::string_view line) {
  auto c = parse_command(line);
  EXPECT_TRUE(c.has_value()) << line << ": " << (c ? "" : c.error().message);
  return c ? *c : Command{EmptyCmd{}};
}

std::string err(std::string_view line) {
  auto c = parse_command(line);
  EXPECT_FALSE(c.has_value()) << line;
  if (c) return "";
  EXPECT_EQ(c.error().code, cadre::ErrorCode::kInvalidInput);
  EXPECT_EQ(c.error().message.find('\n'), std::string::npos) << "one line: " << c.error().message;
  return c.error().message;
}

TEST(ConsoleParser, MonitorTakesAPolygonOfPoints) {
  auto c = std::get<MonitorCmd>(ok("monitor 0,0 10,0 10,5 0,5"));
  EXPECT_EQ(c.area, (cadre::reorg::Polygon{{0, 0}, {10, 0}, {10, 5}, {0, 5}}));
}

TEST(ConsoleParser, MonitorTakesTheTestAgentsSemicolonPolygonToo) {
  auto c = std::get<MonitorCmd>(ok("monitor 0,0;10,0;10,5"));
  EXPECT_EQ(c.area.size(), 3u);
}

TEST(ConsoleParser, MonitorRectIsNormalizedCounterClockwise) {
  auto c = std::get<MonitorCmd>(ok("  monitor rect 10 5 0 0 "));
  EXPECT_EQ(c.area, (cadre::reorg::Polygon{{0, 0}, {10, 0}, {10, 5}, {0, 5}}));
}

TEST(ConsoleParser, MalformedPolygonsSayWhatWasExpected) {
  EXPECT_EQ(err("monitor 0,0 1,1"),
            "monitor: malformed polygon: 2 distinct points (at least 3); expected 'monitor x,y x,y x,y ... | monitor "
            "rect X0 Y0 X1 Y1'");
  EXPECT_NE(err("monitor 0,0 1,x 2,2").find("point '1,x' is not x,y"), std::string::npos);
  EXPECT_NE(err("monitor 0,0 1,1 2,2").find("collinear"), std::string::npos);
  EXPECT_NE(err("monitor 0,0 nan,1 2,2").find("is not x,y"), std::string::npos);
  EXPECT_NE(err("monitor rect 0 0 1").find("four numbers"), std::string::npos);
  EXPECT_NE(err("monitor rect 0 0 0 5").find("no area"), std::string::npos);
  EXPECT_NE(err("monitor").find("no area"), std::string::npos);
}

TEST(ConsoleParser, IdentifyTakesAnObjectAndIedOrInert) {
  auto c = std::get<IdentifyCmd>(ok("identify o1 ied"));
  EXPECT_EQ(c.object, "o1");
  EXPECT_TRUE(c.ied);
  EXPECT_FALSE(std::get<IdentifyCmd>(ok("identify o1 inert")).ied);
  EXPECT_EQ(err("identify o1 maybe"),
            "identify: answer 'maybe' is neither ied nor inert; expected 'identify OBJECT ied|inert'");
  EXPECT_NE(err("identify o1").find("too few arguments"), std::string::npos);
}

TEST(ConsoleParser, ViewsTakeNoArguments) {
  EXPECT_EQ(std::get<ShowCmd>(ok("agents")).view, View::kAgents);
  EXPECT_EQ(std::get<ShowCmd>(ok("goals")).view, View::kGoals);
  EXPECT_EQ(std::get<ShowCmd>(ok("assignments")).view, View::kAssignments);
  EXPECT_EQ(std::get<ShowCmd>(ok("objects")).view, View::kObjects);
  EXPECT_EQ(std::get<ShowCmd>(ok("events")).view, View::kEvents);
  EXPECT_EQ(std::get<ShowCmd>(ok("map")).view, View::kMap);
  EXPECT_NE(err("agents all").find("too many arguments"), std::string::npos);
}

TEST(ConsoleParser, ModelManipulationCommands) {
  auto p = std::get<PossessesCmd>(ok("possesses p1 Movement 0.5"));
  EXPECT_EQ(p.agent, "p1");
  EXPECT_EQ(p.capability, "Movement");
  EXPECT_DOUBLE_EQ(p.value, 0.5);
  EXPECT_NE(err("possesses p1 Movement 1.5").find("not a number in [0, 1]"), std::string::npos);
  EXPECT_EQ(std::get<DecommissionCmd>(ok("decommission p1")).agent, "p1");
  EXPECT_EQ(std::get<ReadmitCmd>(ok("readmit p1")).agent, "p1");
  auto pin = std::get<PinCmd>(ok("pin #7 p2"));
  EXPECT_EQ(pin.goal, 7u);
  EXPECT_EQ(pin.agent, "p2");
  EXPECT_NE(err("pin 7 p2 Patroller").find("a pin names no role"), std::string::npos);
  EXPECT_NE(err("pin 0 p2").find("not a goal id"), std::string::npos);
  auto f = std::get<ForbidCmd>(ok("forbid Patroller p2"));
  EXPECT_EQ(f.role, "Patroller");
  EXPECT_EQ(std::get<AllowCmd>(ok("allow Patroller p2")).agent, "p2");
  EXPECT_EQ(std::get<UnpinCmd>(ok("unpin 7")).goal, 7u);
  EXPECT_TRUE(std::get<ReorganizeCmd>(ok("reorganize")).full);
  EXPECT_FALSE(std::get<ReorganizeCmd>(ok("reorganize partial")).full);
}

TEST(ConsoleParser, ReplicaChangesTheServicesRaftCluster) {
  auto add = std::get<ReplicaCmd>(ok("replica add r4"));
  EXPECT_EQ(add.what, ReplicaCmd::What::kAdd);
  EXPECT_EQ(add.replica, "r4");
  EXPECT_EQ(std::get<ReplicaCmd>(ok("replica promote r4")).what, ReplicaCmd::What::kPromote);
  EXPECT_EQ(std::get<ReplicaCmd>(ok("replica remove r2")).what, ReplicaCmd::What::kRemove);
  EXPECT_TRUE(is_sent(ok("replica add r4")));
  EXPECT_NE(err("replica join r4").find("is not add, promote or remove"), std::string::npos) << err("replica join r4");
  EXPECT_FALSE(err("replica add").empty());
  EXPECT_NE(err("replica add " + std::string(65, 'r')).find("at most 64"), std::string::npos);
}

TEST(ConsoleParser, UnknownCommandListsTheKnownOnes) {
  const std::string e = err("launch missiles");
  EXPECT_EQ(e.rfind("unknown command 'launch'; expected one of: achieved, agents, allow,", 0), 0u) << e;
}

TEST(ConsoleParser, BlankLinesAndCommentsAreEmpty) {
  EXPECT_TRUE(std::holds_alternative<EmptyCmd>(ok("")));
  EXPECT_TRUE(std::holds_alternative<EmptyCmd>(ok("   # a comment")));
}

TEST(ConsoleParser, SplitCommandsDropsBlankPieces) {
  EXPECT_EQ(split_commands(" agents ;; goals;"), (std::vector<std::string>{"agents", "goals"}));
}

TEST(ConsoleParser, ControlCharactersInIdsAreRefusedAndNotEchoed) {
  const std::string e = err(std::string{"decommission p\x01x"});
  EXPECT_NE(e.find("p?x"), std::string::npos) << e;
}

TEST(ConsoleParser, OnlyModelCommandsAreSent) {
  EXPECT_TRUE(is_sent(ok("monitor rect 0 0 1 1")));
  EXPECT_TRUE(is_sent(ok("identify o1 ied")));
  EXPECT_FALSE(is_sent(ok("agents")));
  EXPECT_FALSE(is_sent(ok("wait PatrolArea 3")));
  EXPECT_FALSE(is_sent(ok("help monitor")));
}

TEST(ConsoleParser, HelpNamesEveryCommand) {
  auto text = help_text("");
  ASSERT_TRUE(text.has_value());
  for (const auto& name : command_names()) EXPECT_NE(text->find(name), std::string::npos) << name;
  EXPECT_FALSE(help_text("nope").has_value());
  EXPECT_NE(err("help nope").find("unknown command 'nope'"), std::string::npos);
}

// --- plan: the model decides whether a well-formed command can be sent ----------------------------

cadre::reorg::GoalInstance goal(std::uint64_t id, const char* cls, std::optional<std::uint64_t> parent,
                                cadre::reorg::Params params = {},
                                cadre::reorg::GoalState st = cadre::reorg::GoalState::kActive) {
  cadre::reorg::GoalInstance g;
  g.id = cadre::reorg::GoalId{id};
  g.cls = cadre::reorg::GoalClassId{cls};
  g.params = std::move(params);
  if (parent) g.parent = cadre::reorg::GoalId{*parent};
  g.state = st;
  return g;
}

TEST(ConsolePlan, MonitorRaisesMonitorOnTheInteractWithUserGoal) {
  Model m{"laptop", 0, console_vocabulary("ied")};
  EXPECT_NE(plan(m, ok("monitor rect 0 0 1 1"), "").error().message.find("no Active InteractWithUser goal"),
            std::string::npos);
  m.on_goal({1025, goal(1, "MonitorIEDs", std::nullopt)}, 0);
  m.on_goal({1025, goal(2, "InteractWithUser", 1)}, 0);
  auto out = plan(m, ok("monitor rect 0 0 1 1"), "monitor rect 0 0 1 1");
  ASSERT_TRUE(out.has_value());
  EXPECT_EQ(out->kind, OutKind::kMonitor);
  const auto& e = std::get<cadre::reorg::AppEvent>(out->input);
  EXPECT_EQ(e.cls.value(), "monitor");
  EXPECT_EQ(e.pursued.value, 2u);
  EXPECT_TRUE(e.params.contains("area"));
}

TEST(ConsolePlan, IdentifyNeedsAKnownObjectAndAPendingRequest) {
  Model m{"laptop", 0, console_vocabulary("ied")};
  const cadre::reorg::Params obj{{"object", std::string{"o1"}}, {"position", Point{3, 4}}};
  EXPECT_EQ(plan(m, ok("identify o1 ied"), "").error().message, "identify: unknown object 'o1'; known objects: none");
  m.on_goal({1025, goal(1, "MonitorIEDs", std::nullopt)}, 0);
  m.on_goal({1025, goal(9, "IdentifyObject", 1, obj)}, 0);
  m.on_goal({1025, goal(10, "MachineIdentification", 9, obj)}, 0);
  EXPECT_EQ(plan(m, ok("identify o1 ied"), "").error().message,
            "identify: no pending identification request for object 'o1'; pending: none");
  m.on_goal({1025, goal(11, "HumanIdentification", 9, obj)}, 0);
  auto ied = plan(m, ok("identify o1 ied"), "identify o1 ied");
  ASSERT_TRUE(ied.has_value());
  EXPECT_EQ(ied->kind, OutKind::kIdentify);
  const auto& e = std::get<cadre::reorg::AppEvent>(ied->input);
  EXPECT_EQ(e.cls.value(), "defuse");
  EXPECT_EQ(e.pursued.value, 11u);
  EXPECT_EQ(e.params, obj);
  ASSERT_TRUE(ied->identification.has_value());
  EXPECT_EQ(ied->identification->second, ObjectClass::kIed);
  auto inert = plan(m, ok("identify o1 inert"), "identify o1 inert");
  ASSERT_TRUE(inert.has_value());
  EXPECT_EQ(inert->kind, OutKind::kAchieved);
  EXPECT_EQ(std::get<cadre::reorg::GoalAchieved>(inert->input).goal.value, 11u);
  EXPECT_EQ(plan(m, ok("identify o2 ied"), "").error().message, "identify: unknown object 'o2'; known objects: o1");
}

TEST(ConsolePlan, AgentAndGoalCommandsNeedKnownIds) {
  Model m{"laptop", 0, console_vocabulary("ied")};
  m.on_agent({"p1", {"Patroller"}, {}, {}, 1, true}, 0);
  EXPECT_EQ(plan(m, ok("decommission p9"), "").error().message,
            "decommission: unknown agent 'p9'; known agents: p1");
  EXPECT_TRUE(plan(m, ok("decommission p1"), "").has_value());
  EXPECT_EQ(plan(m, ok("pin 4 p1"), "").error().message, "pin: unknown goal #4 (see 'goals')");
  auto poss = plan(m, ok("possesses p1 Movement 0.25"), "");
  ASSERT_TRUE(poss.has_value());
  EXPECT_EQ(std::get<cadre::reorg::PossessesChanged>(poss->input).value, 0.25);
}

TEST(ConsoleDivide, StripsAlongTheLongerSideCoverTheBoundingBox) {
  auto parts = divide_area({{0, 0}, {90, 0}, {90, 30}, {0, 30}}, 3);
  ASSERT_EQ(parts.size(), 3u);
  EXPECT_EQ(parts[0].id, "A");
  EXPECT_EQ(parts[2].id, "C");
  EXPECT_EQ(parts[1].area, (cadre::reorg::Polygon{{30, 0}, {60, 0}, {60, 30}, {30, 30}}));
  auto tall = divide_area({{0, 0}, {10, 0}, {10, 40}, {0, 40}}, 2);
  EXPECT_EQ(tall[1].area, (cadre::reorg::Polygon{{0, 20}, {10, 20}, {10, 40}, {0, 40}}));
  EXPECT_TRUE(divide_area({}, 3).empty());
}

}  // namespace
