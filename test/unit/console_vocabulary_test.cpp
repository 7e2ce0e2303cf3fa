// The console core with vocabularies other than the IED organization's: the wildfire
// organization's console: section (config/organizations/wildfire.yaml) and a small organization
// written here whose every name differs from the IED ones. A name of the IED organization left in
// the console's code (a goal class, an event, a parameter) makes these fail. Also: what the
// console says when a vocabulary lacks a part, and where the map draws the agents.
#include <gtest/gtest.h>

#include "cadre/console/command.hpp"
#include "cadre/console/model.hpp"
#include "cadre/console/views.hpp"
#include "cadre/reorg/config/loader.hpp"
#include "console_test_vocabulary.hpp"

namespace {

using namespace cadre::console;
using cadre::console::test_support::console_vocabulary;
using cadre::reorg::GoalState;
using cadre::reorg::Params;
using cadre::reorg::Point;
using cadre::reorg::Polygon;

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE((haystack).find(needle), std::string::npos) << "'" << (needle) << "' not in:\n" << (haystack)

Command ok(std::string_view line) {
  auto c = parse_command(line);
  EXPECT_TRUE(c.has_value()) << line;
  return c ? *c : Command{EmptyCmd{}};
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

AssignmentInfo assign(std::uint64_t goal_id, const char* agent, const char* role, const char* cls, Params params = {}) {
  AssignmentInfo a;
  a.epoch = 7;
  a.assignment.agent = cadre::reorg::AgentId{agent};
  a.assignment.role = cadre::reorg::RoleId{role};
  a.assignment.goal = cadre::reorg::GoalId{goal_id};
  a.assignment.potential = 1'000'000;
  a.goal_class = cls;
  a.params = std::move(params);
  return a;
}

Polygon rect(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

// The wildfire team: the console is the ground station, pursuing PlanSurvey.
Model wildfire() {
  Model m{"ground-station", 0, console_vocabulary("wildfire"), "config/organizations/wildfire.yaml"};
  m.on_replica({"r1", 7, true, true}, 0);
  m.on_agent({"ground-station", {"GroundStation"}, {{"Communication", 1.0}, {"MissionPlanning", 1.0}}, {}, 1, true}, 0);
  m.on_agent({"scout-1", {"ScoutDrone"}, {{"Flight", 1.0}}, {12, 8, 0}, 1, true}, 0);
  m.on_goal({7, goal(1, "WatchForest", std::nullopt)}, 0);
  m.on_goal({7, goal(2, "PlanSurvey", 1)}, 0);
  m.on_assignment(assign(2, "ground-station", "Planner", "PlanSurvey"), 0);
  m.settle(0);
  return m;
}

TEST(ConsoleWildfire, MonitorRaisesTheSectorEventOnPlanSurveyWithTheFixedParameters) {
  Model m{"ground-station", 0, console_vocabulary("wildfire")};
  auto none = plan(m, ok("monitor rect 0 0 10 10"), "");
  ASSERT_FALSE(none.has_value());
  EXPECT_CONTAINS(none.error().message, "no Active PlanSurvey goal to raise sector on");
  m = wildfire();
  auto out = plan(m, ok("monitor rect 0 0 40 20"), "monitor rect 0 0 40 20");
  ASSERT_TRUE(out.has_value()) << out.error().message;
  EXPECT_EQ(out->kind, OutKind::kMonitor);
  const auto& e = std::get<cadre::reorg::AppEvent>(out->input);
  EXPECT_EQ(e.cls.value(), "sector");
  EXPECT_EQ(e.pursued.value, 2u);
  ASSERT_EQ(e.params.size(), 2u);
  EXPECT_EQ(std::get<Polygon>(e.params.at("area")), rect(0, 0, 40, 20));
  EXPECT_EQ(std::get<std::string>(e.params.at("sector")), "operator");
}

TEST(ConsoleWildfire, IdentifyIsUnavailableAndSaysWhy) {
  const Model m = wildfire();
  auto out = plan(m, ok("identify s1 ied"), "");
  ASSERT_FALSE(out.has_value());
  EXPECT_EQ(out.error().message,
            "identify: unavailable: the organization file (config/organizations/wildfire.yaml) has no "
            "console.identify section (config/README.md)");
  const auto missing = unavailable(m.vocabulary());
  ASSERT_EQ(missing.size(), 2u);
  EXPECT_EQ(missing[0], "identify: no console.identify");
  EXPECT_EQ(missing[1], "area division by the console's agent: no console.divide");
  EXPECT_CONTAINS(render_text(View::kStatus, m, {}), "unavailable: identify: no console.identify\n");
}

TEST(ConsoleWildfire, SmokeReportsAreObjectsNamedByTheirSectorAndAConfirmedFireIsPositive) {
  Model m = wildfire();
  const Params smoke{{"sector", std::string{"north"}}, {"position", Point{14, 9}}};
  // An IED organization's object goal means nothing here.
  m.on_goal({7, goal(3, "IdentifyObject", 1, {{"object", std::string{"o1"}}, {"position", Point{1, 1}}})}, 100);
  m.on_goal({7, goal(4, "ConfirmFire", 1, smoke)}, 100);
  m.settle(100);
  auto objs = m.objects();
  ASSERT_EQ(objs.size(), 1u);
  EXPECT_EQ(objs[0].id, "north");
  EXPECT_EQ(objs[0].position, (Point{14, 9}));
  EXPECT_EQ(objs[0].state, "ConfirmFire active");
  EXPECT_EQ(m.events().back().text, "object found: north at (14, 9)");

  m.on_goal({7, goal(5, "ThermalCheck", 4, smoke)}, 200);
  m.on_assignment(assign(5, "scout-1", "ThermalInspector", "ThermalCheck", smoke), 200);
  EXPECT_EQ(m.objects()[0].state, "ThermalCheck by scout-1");
  EXPECT_EQ(m.objects()[0].classification, ObjectClass::kSuspicious);

  m.on_goal({7, goal(5, "ThermalCheck", 4, smoke, GoalState::kAchieved)}, 300);
  m.on_goal({7, goal(6, "RespondToFire", 1, smoke)}, 300);
  EXPECT_EQ(m.objects()[0].classification, ObjectClass::kIed);
  EXPECT_EQ(m.objects()[0].state, "ied: RespondToFire unassigned");
  EXPECT_TRUE(m.requests().empty());

  // The goal events name the smoke report by its sector.
  m.settle(300);
  bool labelled = false;
  for (const auto& e : m.events()) labelled |= e.text == "goal #6 RespondToFire(north) active";
  EXPECT_TRUE(labelled);
}

TEST(ConsoleWildfire, AFalseAlarmIsNegative) {
  Model m = wildfire();
  const Params smoke{{"sector", std::string{"east"}}, {"position", Point{3, 3}}};
  m.on_goal({7, goal(4, "ConfirmFire", 1, smoke, GoalState::kAchieved)}, 100);
  m.on_goal({7, goal(5, "VisualCheck", 4, smoke, GoalState::kAchieved)}, 100);
  ASSERT_EQ(m.objects().size(), 1u);
  EXPECT_EQ(m.objects()[0].classification, ObjectClass::kInert);
  EXPECT_EQ(m.objects()[0].state, "inert");
}

TEST(ConsoleWildfire, TheMapDrawsTheSurveySectorsAndTheDronesWhereTheyAre) {
  Model m = wildfire();
  const Params north{{"sector", std::string{"north"}}, {"area", rect(0, 10, 40, 20)}};
  const Params south{{"sector", std::string{"south"}}, {"area", rect(0, 0, 40, 10)}};
  m.on_goal({7, goal(3, "SurveySector", 1, north)}, 100);
  m.on_goal({7, goal(4, "SurveySector", 1, south)}, 100);
  m.on_assignment(assign(3, "scout-1", "Surveyor", "SurveySector", north), 100);
  ViewOptions o;
  o.map_width = 40;
  o.map_height = 10;
  const std::string map = render_text(View::kMap, m, o);
  EXPECT_CONTAINS(map, "a = #3 SurveySector north scout-1 (Surveyor)\n");
  EXPECT_CONTAINS(map, "b = #4 SurveySector south (unassigned)\n");
  EXPECT_CONTAINS(map, "1 = scout-1 (12.0, 8.0)\n");
  // scout-1 at (12, 8): 1 m per column, 2 m per row: column 12, row (20 - 8) / 2 = 6 (y grows upwards).
  EXPECT_EQ(map.substr(0, map.find('\n')), "y 20");
  std::vector<std::string> rows;
  for (std::size_t p = 0, q; (q = map.find('\n', p)) != std::string::npos; p = q + 1) rows.push_back(map.substr(p, q - p));
  ASSERT_GT(rows.size(), 4u);
  EXPECT_EQ(rows[2 + 6][1 + 12], '1') << map;
  // The ground station announced no pose (this console has none): not drawn at (0, 0).
  EXPECT_EQ(map.find("ground-station"), std::string::npos) << map;
}

// An organization written here: every name differs from the IED organization's and wildfire's.
constexpr const char* kHarbour = R"(organization: harbour
capabilities:
  - {id: Talk}
  - {id: Dive}
events:
  - {id: survey, params: {zone: polygon, label: string}}
  - {id: sighting, params: {thing: string, at: point}}
  - {id: unsure, params: {thing: string, at: point}}
  - {id: confirm, params: {thing: string, at: point}}
goals:
  root: KeepHarbour
  classes:
    - {id: KeepHarbour, decomposition: and, children: [TalkToCaptain, SweepZone, CheckThing, AskCaptain, RemoveThing]}
    - {id: TalkToCaptain}
    - {id: SweepZone, params: {zone: polygon, label: string}}
    - {id: CheckThing, params: {thing: string, at: point}}
    - {id: AskCaptain, params: {thing: string, at: point}}
    - {id: RemoveThing, params: {thing: string, at: point}}
  triggers:
    - {from: TalkToCaptain, to: SweepZone, on: survey}
    - {from: SweepZone, to: CheckThing, on: sighting}
    - {from: CheckThing, to: AskCaptain, on: unsure}
    - {from: AskCaptain, to: RemoveThing, on: confirm}
console:
  agent_type: Bridge
  monitor: {goal: TalkToCaptain, event: survey, area_param: zone, params: {label: whole}}
  objects: {goals: [CheckThing, AskCaptain, RemoveThing], positive: [RemoveThing], id_param: thing, position_param: at}
  identify: {goal: AskCaptain, answer: confirm}
  areas: {monitored: [SweepZone], area_param: zone, name_param: label}
roles:
  - {id: Captain, requires: [Talk], achieves: {TalkToCaptain: 1.0, AskCaptain: 1.0}}
  - {id: Sweeper, requires: [Dive], achieves: {SweepZone: 1.0, CheckThing: 1.0, RemoveThing: 1.0}}
agent_types:
  - {id: Bridge, possesses: {Talk: 1.0}}
  - {id: Diver, possesses: {Dive: 1.0}}
)";

Vocabulary harbour() {
  auto f = cadre::reorg::config::parse_organization_file(kHarbour, "harbour.yaml");
  EXPECT_TRUE(f.has_value()) << (f ? "" : f.error().message);
  if (!f || !f->console) return {};
  return *f->console;
}

TEST(ConsoleOtherNames, IdentifyAnswersWithTheSectionsEventAndTheRequestsParameters) {
  Model m{"bridge", 0, harbour(), "harbour.yaml"};
  const Params thing{{"thing", std::string{"buoy-3"}}, {"at", Point{5, 6}}};
  m.on_goal({7, goal(1, "KeepHarbour", std::nullopt)}, 0);
  m.on_goal({7, goal(2, "TalkToCaptain", 1)}, 0);
  m.on_goal({7, goal(4, "CheckThing", 1, thing, GoalState::kAchieved)}, 0);
  m.on_goal({7, goal(5, "AskCaptain", 1, thing)}, 0);
  m.on_assignment(assign(5, "bridge", "Captain", "AskCaptain", thing), 0);
  m.settle(0);
  ASSERT_EQ(m.requests().size(), 1u);
  EXPECT_EQ(m.requests()[0].object, "buoy-3");
  EXPECT_EQ(m.requests()[0].position, (Point{5, 6}));
  EXPECT_EQ(m.objects()[0].state, "awaiting operator");
  EXPECT_EQ(m.events().back().text,
            "identification requested: buoy-3 at (5, 6) (goal #5): answer 'identify buoy-3 ied|inert'");

  auto yes = plan(m, ok("identify buoy-3 ied"), "identify buoy-3 ied");
  ASSERT_TRUE(yes.has_value()) << yes.error().message;
  EXPECT_EQ(yes->kind, OutKind::kIdentify);
  const auto& e = std::get<cadre::reorg::AppEvent>(yes->input);
  EXPECT_EQ(e.cls.value(), "confirm");
  EXPECT_EQ(e.pursued.value, 5u);
  EXPECT_EQ(e.params, thing);
  auto no = plan(m, ok("identify buoy-3 inert"), "");
  ASSERT_TRUE(no.has_value());
  EXPECT_EQ(std::get<cadre::reorg::GoalAchieved>(no->input).goal.value, 5u);

  auto mon = plan(m, ok("monitor rect 0 0 5 5"), "");
  ASSERT_TRUE(mon.has_value()) << mon.error().message;
  const auto& me = std::get<cadre::reorg::AppEvent>(mon->input);
  EXPECT_EQ(me.cls.value(), "survey");
  EXPECT_EQ(me.pursued.value, 2u);
  EXPECT_TRUE(me.params.contains("zone"));
  EXPECT_EQ(std::get<std::string>(me.params.at("label")), "whole");

  // The operator answered: the positive goal makes the thing an IED.
  m.on_goal({7, goal(5, "AskCaptain", 1, thing, GoalState::kAchieved)}, 10);
  m.on_goal({7, goal(6, "RemoveThing", 1, thing)}, 10);
  EXPECT_EQ(m.objects()[0].classification, ObjectClass::kIed);
  EXPECT_TRUE(m.requests().empty());
}

TEST(ConsoleOtherNames, TheMonitoredAreaIsTheSectionsGoalsArea) {
  Model m{"bridge", 0, harbour(), "harbour.yaml"};
  m.on_goal({7, goal(3, "SweepZone", std::nullopt, {{"zone", rect(0, 0, 20, 10)}, {"label", std::string{"whole"}}})}, 0);
  ViewOptions o;
  o.map_width = 20;
  o.map_height = 5;
  const std::string map = render_text(View::kMap, m, o);
  EXPECT_EQ(map.rfind("y 10\n", 0), 0u) << map;
  EXPECT_CONTAINS(map, "|....................|");
}

TEST(ConsoleNoSection, MonitorAndIdentifyAreUnavailableAndTheViewsStillWork) {
  Model m{"laptop", 0, Vocabulary{}, "plain.yaml"};
  m.on_goal({1, goal(1, "MonitorIEDs", std::nullopt)}, 0);
  m.on_goal({1, goal(2, "InteractWithUser", 1)}, 0);
  m.on_goal({1, goal(3, "IdentifyObject", 1, {{"object", std::string{"o1"}}, {"position", Point{1, 1}}})}, 0);
  m.on_goal({1, goal(4, "HumanIdentification", 3, {{"object", std::string{"o1"}}, {"position", Point{1, 1}}})}, 0);
  m.settle(0);
  auto mon = plan(m, ok("monitor rect 0 0 1 1"), "");
  ASSERT_FALSE(mon.has_value());
  EXPECT_EQ(mon.error().message,
            "monitor: unavailable: the organization file (plain.yaml) has no console.monitor section (config/README.md)");
  auto id = plan(m, ok("identify o1 ied"), "");
  ASSERT_FALSE(id.has_value());
  EXPECT_CONTAINS(id.error().message, "identify: unavailable:");
  EXPECT_TRUE(m.objects().empty());
  EXPECT_TRUE(m.requests().empty());
  EXPECT_EQ(unavailable(m.vocabulary()).size(), 6u);
  EXPECT_CONTAINS(render_text(View::kStatus, m, {}), "unavailable: monitor: no console.monitor\n");
  EXPECT_EQ(render_text(View::kMap, m, {}).rfind("no monitored area yet", 0), 0u);
  // Commands that need no vocabulary still plan.
  EXPECT_TRUE(plan(m, ok("reorganize"), "").has_value());
}

TEST(ConsoleMap, EveryAgentIsDrawnWhereItSaysItIsButAConsoleWithoutAPose) {
  Model m{"laptop", 0, console_vocabulary("ied")};
  m.on_goal({1, goal(3, "MonitorArea", std::nullopt, {{"area", rect(0, 0, 10, 10)}})}, 0);
  m.on_agent({"laptop", {"Laptop"}, {}, {0, 0, 0}, 1, true}, 0);          // this console, no --pose
  m.on_agent({"laptop-2", {"Laptop"}, {}, {0, 0, 0}, 1, true}, 0);        // another console, no --pose
  m.on_agent({"laptop-3", {"Laptop"}, {}, {9, 9, 0}, 1, true}, 0);        // another console with one
  m.on_agent({"p1", {"Patroller"}, {}, {0, 0, 0}, 1, true}, 0);           // a robot at the origin
  m.on_agent({"p2", {"Patroller"}, {}, {5, 2, 0}, 1, true}, 0);
  m.on_agent({"d1", {"Defuser", "Laptop"}, {}, {7, 7, 0}, 1, true}, 0);   // a robot that is also a Laptop
  ViewOptions o;
  o.map_width = 10;
  o.map_height = 10;
  std::string map = render_text(View::kMap, m, o);
  EXPECT_EQ(map.find("= laptop "), std::string::npos) << map;
  EXPECT_EQ(map.find("= laptop-2 "), std::string::npos) << map;
  EXPECT_CONTAINS(map, "= laptop-3 (9.0, 9.0)");
  EXPECT_CONTAINS(map, "= p1 (0.0, 0.0)");
  EXPECT_CONTAINS(map, "= p2 (5.0, 2.0)");
  EXPECT_CONTAINS(map, "= d1 (7.0, 7.0)");
  // With --pose the console's own agent is drawn where it is, (0, 0) included.
  m.set_own_pose(Pose{0, 0, 0});
  map = render_text(View::kMap, m, o);
  EXPECT_CONTAINS(map, "= laptop (0.0, 0.0)");
}

}  // namespace
