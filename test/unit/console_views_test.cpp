// The console's views over a fixed model (the IED team after `monitor`, a division into three
// areas, an object awaiting the operator and a lost patroller), compared with golden files in
// test/unit/golden/console/. CADRE_UPDATE_GOLDEN=1 rewrites them (review the diff).
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "cadre/console/model.hpp"
#include "cadre/console/views.hpp"
#include "console_test_vocabulary.hpp"

namespace {

using namespace cadre::console;
using cadre::reorg::GoalState;
using cadre::reorg::Params;
using cadre::reorg::Point;
using cadre::reorg::Polygon;
using cadre::console::test_support::console_vocabulary;

const std::string kGoldenDir = std::string{CADRE_SOURCE_DIR} + "/test/unit/golden/console/";

void expect_golden(const std::string& name, const std::string& actual) {
  const std::string path = kGoldenDir + name;
  if (std::getenv("CADRE_UPDATE_GOLDEN") != nullptr) {
    std::ofstream{path} << actual;
    return;
  }
  std::ifstream f{path};
  ASSERT_TRUE(f.good()) << "missing golden file " << path << " (CADRE_UPDATE_GOLDEN=1 writes it)";
  std::stringstream want;
  want << f.rdbuf();
  EXPECT_EQ(actual, want.str()) << "golden " << path;
}

cadre::reorg::GoalInstance goal(std::uint64_t id, const char* cls, std::optional<std::uint64_t> parent,
                                Params params = {}, GoalState st = GoalState::kActive) {
  cadre::reorg::GoalInstance g;
  g.id = cadre::reorg::GoalId{id};
  g.cls = cadre::reorg::GoalClassId{cls};
  g.params = std::move(params);
  if (parent) g.parent = cadre::reorg::GoalId{*parent};
  g.state = st;
  return g;
}

AssignmentInfo assign(std::uint64_t goal_id, const char* agent, const char* role, const char* cls,
                      Params params = {}) {
  AssignmentInfo a;
  a.epoch = 1034;
  a.assignment.agent = cadre::reorg::AgentId{agent};
  a.assignment.role = cadre::reorg::RoleId{role};
  a.assignment.goal = cadre::reorg::GoalId{goal_id};
  a.assignment.potential = 1'000'000;
  a.goal_class = cls;
  a.params = std::move(params);
  return a;
}

Polygon rect(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

// The IED team, step by step, with times 0 ms .. 4000 ms.
Model team() {
  Model m{"laptop", 1000, console_vocabulary("ied"), "config/organizations/ied.yaml"};
  m.on_replica({"r1", 1034, true, true}, 1000);
  const std::map<std::string, double> patroller{
      {"Communication", 1.0}, {"Movement", 1.0}, {"SuspiciousObjectDetection", 1.0}};
  m.on_agent({"laptop", {"Laptop"}, {{"Communication", 1.0}, {"UserInterface", 1.0}}, {}, 1, true}, 1000);
  m.on_agent({"p1", {"Patroller"}, patroller, {10, 20, 0}, 3, true}, 1000);
  m.on_agent({"p2", {"Patroller"}, patroller, {45, 5, 0}, 1, true}, 1000);
  m.on_agent({"p3", {"Patroller"}, patroller, {80, 25, 0}, 1, true}, 1000);
  m.on_goal({1034, goal(1, "MonitorIEDs", std::nullopt)}, 1000);
  m.on_goal({1034, goal(2, "InteractWithUser", 1)}, 1000);
  m.on_assignment(assign(2, "laptop", "UserInteraction", "InteractWithUser"), 1000);
  m.settle(1000);
  const Polygon area = rect(0, 0, 90, 30);
  m.on_goal({1034, goal(3, "MonitorArea", 1, {{"area", area}})}, 1500);
  m.on_goal({1034, goal(4, "DivideArea", 3, {{"area", area}}, GoalState::kAchieved)}, 1500);
  const char* names[] = {"A", "B", "C"};
  const char* holders[] = {"p1", "p2", "p3"};
  for (std::uint64_t i = 0; i < 3; ++i) {
    Params p{{"area_id", std::string{names[i]}}, {"area", rect(30.0 * static_cast<double>(i), 0, 30.0 * static_cast<double>(i + 1), 30)}};
    m.on_goal({1034, goal(5 + i, "PatrolArea", 3, p)}, 1500);
    m.on_assignment(assign(5 + i, holders[i], "Patroller", "PatrolArea", p), 1500);
  }
  m.settle(1500);
  const Params obj{{"object", std::string{"o1"}}, {"position", Point{40, 12}}};
  m.on_goal({1034, goal(8, "IdentifyObject", 1, obj)}, 2000);
  m.on_goal({1034, goal(9, "MachineIdentification", 8, obj, GoalState::kAchieved)}, 2000);
  m.on_goal({1034, goal(10, "HumanIdentification", 8, obj)}, 2000);
  m.on_assignment(assign(10, "laptop", "HumanIdentifier", "HumanIdentification", obj), 2000);
  m.settle(2000);
  m.on_agent_lost("p3", 4000);
  m.on_assignment(assign(7, "p1", "Patroller", "PatrolArea",
                         {{"area_id", std::string{"C"}}, {"area", rect(60, 0, 90, 30)}}),
                  4000);
  m.settle(4000);
  return m;
}

ViewOptions options() {
  ViewOptions o;
  o.map_width = 45;
  o.map_height = 10;
  o.console_id = "console/laptop/test";
  o.in_flight = {"#3 'identify o1 ied' (sent, awaiting ack)"};
  return o;
}

class ConsoleViews : public ::testing::TestWithParam<View> {};

TEST_P(ConsoleViews, TextMatchesGolden) {
  const Model m = team();
  expect_golden(std::string{to_string(GetParam())} + ".txt", render_text(GetParam(), m, options()));
}

TEST_P(ConsoleViews, JsonMatchesGolden) {
  const Model m = team();
  expect_golden(std::string{to_string(GetParam())} + ".json", render_json(GetParam(), m, options()) + "\n");
}

INSTANTIATE_TEST_SUITE_P(EveryView, ConsoleViews,
                         ::testing::Values(View::kAgents, View::kGoals, View::kAssignments, View::kObjects,
                                           View::kEvents, View::kMap, View::kStatus),
                         [](const ::testing::TestParamInfo<View>& p) { return std::string{to_string(p.param)}; });

TEST(ConsoleDashboard, MatchesGolden) { expect_golden("dashboard.txt", render_dashboard(team(), options())); }

TEST(ConsoleModel, AnEmptyModelSaysSoInEveryView) {
  const Model m{"", 0};
  EXPECT_EQ(render_text(View::kAgents, m, {}), "no agents\n");
  EXPECT_EQ(render_text(View::kGoals, m, {}), "no goals\n");
  EXPECT_EQ(render_text(View::kAssignments, m, {}), "no assignments\n");
  EXPECT_EQ(render_text(View::kObjects, m, {}), "no objects\n");
  EXPECT_EQ(render_text(View::kEvents, m, {}), "no events\n");
  EXPECT_EQ(render_text(View::kMap, m, {}).rfind("no monitored area yet", 0), 0u);
}

TEST(ConsoleModel, TheLostAgentAndTheReorganizationAreEvents) {
  const Model m = team();
  bool lost = false, reorganized = false, requested = false, found = false;
  for (const auto& e : m.events()) {
    lost |= e.kind == EventKind::kAgentLost && e.text == "agent lost: p3 (held #7 PatrolArea)";
    reorganized |= e.kind == EventKind::kReorganized && e.text == "reorganized (lost p3): #7 PatrolArea(C) p3 -> p1";
    requested |= e.kind == EventKind::kIdentificationRequested;
    found |= e.kind == EventKind::kObjectFound;
  }
  EXPECT_TRUE(lost && reorganized && requested && found);
}

TEST(ConsoleModel, AnOlderEpochIsIgnoredAndANewerOneDropsTheOld) {
  Model m = team();
  m.on_goal({1000, goal(99, "DefuseIED", 1)}, 5000);
  EXPECT_FALSE(m.goals().contains(99));
  m.on_goal({2058, goal(1, "MonitorIEDs", std::nullopt)}, 5000);
  EXPECT_EQ(m.goals().size(), 1u);
  EXPECT_TRUE(m.assignments().empty());
  EXPECT_EQ(m.epoch(), 2058u);
}

TEST(ConsoleModel, NoPrimaryOnceThePrimaryIsLost) {
  Model m = team();
  ASSERT_TRUE(m.primary().has_value());
  m.on_replica_lost("r1", 5000);
  m.settle(5000);
  EXPECT_FALSE(m.primary().has_value());
  EXPECT_EQ(m.events().back().text, "no primary reachable");
}

TEST(ConsoleModel, AnIedAnswerShowsTheObjectAsIed) {
  Model m = team();
  m.on_goal({1034, goal(10, "HumanIdentification", 8, {{"object", std::string{"o1"}}}, GoalState::kAchieved)}, 5000);
  m.on_goal({1034, goal(11, "DefuseIED", 1, {{"object", std::string{"o1"}}, {"position", Point{40, 12}}})}, 5000);
  const auto objs = m.objects();
  ASSERT_EQ(objs.size(), 1u);
  EXPECT_EQ(objs[0].classification, ObjectClass::kIed);
  EXPECT_EQ(objs[0].state, "ied: DefuseIED unassigned");
  EXPECT_TRUE(m.requests().empty());
}

}  // namespace
