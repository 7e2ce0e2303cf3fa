// cadre::reorg::config: the shipped files load; every class of bad input is rejected with
// "FILE:LINE:COL: error: WHAT, expected EXPECTED"; scenarios of every step kind parse.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cadre/reorg/config/loader.hpp"

namespace cadre::reorg::config {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

std::string source_path(const std::string& relative) {
  return std::string(CADRE_SOURCE_DIR) + "/" + relative;
}

// Joins lines with '\n' so that element i is line i + 1 of the text.
std::string lines(std::initializer_list<std::string_view> ls) {
  std::string out;
  for (auto l : ls) {
    out += l;
    out += '\n';
  }
  return out;
}

Organization load_org_or_die(const std::string& relative) {
  auto org = load_organization(source_path(relative));
  if (!org) ADD_FAILURE() << org.error().message;
  return org ? *org : Organization{};
}

// A small organization; the bad-input tests below change one line of it.
std::vector<std::string> mini_org_lines() {
  return {
      "organization: mini",                                                                 // 1
      "capabilities:",                                                                      // 2
      "  - {id: Movement}",                                                                 // 3
      "  - {id: Communication}",                                                            // 4
      "events:",                                                                            // 5
      "  - {id: patrol, params: {area_id: string, area: polygon}}",                         // 6
      "goals:",                                                                             // 7
      "  root: Root",                                                                       // 8
      "  classes:",                                                                         // 9
      "    - {id: Root, decomposition: and, children: [Plan, Patrol]}",                     // 10
      "    - {id: Plan}",                                                                   // 11
      "    - {id: Patrol, params: {area_id: string, area: polygon}}",                       // 12
      "  triggers:",                                                                        // 13
      "    - {from: Plan, to: Patrol, on: patrol}",                                         // 14
      "roles:",                                                                             // 15
      "  - {id: Planner, requires: [Communication], achieves: {Plan: 1.0}}",                // 16
      "  - {id: Patroller, requires: [Communication, Movement], achieves: {Patrol: 1.0}}",  // 17
      "agent_types:",                                                                       // 18
      "  - {id: Robot, possesses: {Communication: 1.0, Movement: 1.0}}",                    // 19
  };
}

std::string mini_org(int line = 0, std::string_view replacement = {}) {
  auto ls = mini_org_lines();
  if (line > 0) ls[static_cast<std::size_t>(line - 1)] = std::string(replacement);
  std::string out;
  for (const auto& l : ls) out += l + "\n";
  return out;
}

std::string org_error(const std::string& text) {
  auto org = parse_organization(text, "org.yaml");
  if (org) return "(parsed without error)";
  EXPECT_EQ(org.error().code, ErrorCode::kInvalidInput) << org.error().message;
  return org.error().message;
}

// --- shipped files -------------------------------------------------------------------------------

TEST(ShippedConfig, OrganizationsLoadWithoutErrorsOrWarnings) {
  for (const char* file : {"config/organizations/ied.yaml", "config/organizations/wildfire.yaml"}) {
    std::vector<Diagnostic> warnings;
    auto org = load_organization(source_path(file), &warnings);
    ASSERT_TRUE(org) << org.error().message;
    EXPECT_TRUE(warnings.empty()) << file << ": " << to_string(warnings.front());
  }
}

TEST(ShippedConfig, TeamsLoadAgainstTheirOrganizations) {
  const Organization ied = load_org_or_die("config/organizations/ied.yaml");
  const Organization wildfire = load_org_or_die("config/organizations/wildfire.yaml");
  const std::vector<std::pair<const Organization*, const char*>> cases{
      {&ied, "config/teams/lab.yaml"},
      {&ied, "config/teams/sim11.yaml"},
      {&wildfire, "config/teams/wildfire.yaml"}};
  for (const auto& [org, file] : cases) {
    std::vector<Diagnostic> warnings;
    auto team = load_team(source_path(file), *org, &warnings);
    ASSERT_TRUE(team) << team.error().message;
    EXPECT_TRUE(warnings.empty()) << file << ": " << to_string(warnings.front());
  }
}

TEST(ShippedConfig, ScenarioFilesLoadWhenPresent) {
  // config/scenarios/ is written alongside; every file there must load against its team.
  const std::filesystem::path dir = source_path("config/scenarios");
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no scenarios yet";
  const Organization ied = load_org_or_die("config/organizations/ied.yaml");
  const Organization wildfire = load_org_or_die("config/organizations/wildfire.yaml");
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    const bool is_wildfire = entry.path().filename().string().starts_with("wildfire");
    auto scenario = load_scenario(entry.path().string(), is_wildfire ? wildfire : ied);
    EXPECT_TRUE(scenario) << scenario.error().message;
  }
}

TEST(IedOrganization, HasTheTablesOfThePaper) {
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  EXPECT_EQ(org.name, "ied");
  EXPECT_EQ(org.roles.size(), 6u);
  EXPECT_EQ(org.capabilities.size(), 8u);
  EXPECT_EQ(org.agent_types.size(), 4u);
  const auto leaves = org.goals.leaves();
  const std::set<GoalClassId> leaf_set(leaves.begin(), leaves.end());
  EXPECT_EQ(leaf_set, (std::set<GoalClassId>{GoalClassId{"InteractWithUser"}, GoalClassId{"DivideArea"},
                                             GoalClassId{"PatrolArea"}, GoalClassId{"MachineIdentification"},
                                             GoalClassId{"HumanIdentification"}, GoalClassId{"DefuseIED"}}));
  EXPECT_EQ(leaves.size(), 6u);
}

TEST(IedOrganization, GoalTreeIsFigure3) {
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  const GoalModel& m = org.goals;
  EXPECT_EQ(m.root, GoalClassId{"MonitorIEDs"});
  EXPECT_EQ(m.goals.size(), 9u);
  EXPECT_EQ(m.triggers.size(), 6u);
  EXPECT_TRUE(m.precedences.empty());
  EXPECT_TRUE(
      std::none_of(m.triggers.begin(), m.triggers.end(), [](const Trigger& t) { return t.negative; }));
  EXPECT_TRUE(std::all_of(m.goals.begin(), m.goals.end(), [](const GoalClass& g) {
    return g.is_leaf() || g.decomposition == Decomposition::kAnd;
  }));
  const GoalClass* divide = m.find_goal(GoalClassId{"DivideArea"});
  ASSERT_NE(divide, nullptr);
  ASSERT_TRUE(divide->parent);  // link() was called
  EXPECT_EQ(*divide->parent, GoalClassId{"MonitorArea"});
  const GoalClass* patrol = m.find_goal(GoalClassId{"PatrolArea"});
  ASSERT_NE(patrol, nullptr);
  ASSERT_EQ(patrol->params.size(), 2u);
  EXPECT_EQ(patrol->params[0].name, "area_id");
  EXPECT_EQ(patrol->params[0].type, ParamType::kString);
  EXPECT_EQ(patrol->params[1].type, ParamType::kPolygon);
  EXPECT_FALSE(m.is_event_triggered(GoalClassId{"DivideArea"}));
  EXPECT_FALSE(m.is_event_triggered(GoalClassId{"MachineIdentification"}));
  EXPECT_TRUE(m.is_event_triggered(GoalClassId{"HumanIdentification"}));
  EXPECT_FALSE(m.is_event_triggered(GoalClassId{"InteractWithUser"}));
  const EventClass* patrol_event = m.find_event(EventClassId{"patrol"});
  ASSERT_NE(patrol_event, nullptr);
  EXPECT_EQ(patrol_event->params.size(), 2u);
}

TEST(IedOrganization, RolesTypesAndPoliciesFollowTables1To3) {
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  const Role* patroller = org.find_role(RoleId{"Patroller"});
  ASSERT_NE(patroller, nullptr);
  EXPECT_EQ(patroller->requires_caps,
            (std::vector<CapabilityId>{CapabilityId{"Communication"}, CapabilityId{"Movement"},
                                       CapabilityId{"SuspiciousObjectDetection"}}));
  EXPECT_DOUBLE_EQ(org.achieves(RoleId{"Patroller"}, GoalClassId{"PatrolArea"}), 1.0);
  EXPECT_EQ(patroller->rcf, RcfKind::kMean);
  const AgentType* laptop = org.find_type(AgentTypeId{"Laptop"});
  ASSERT_NE(laptop, nullptr);
  EXPECT_EQ(laptop->possesses.size(), 4u);
  const Capability* uid = org.find_capability(CapabilityId{"UserInterface"});
  ASSERT_NE(uid, nullptr);
  EXPECT_THAT(uid->description, HasSubstr("displays monitored area"));
  const Policies& p = org.policies;
  EXPECT_FALSE(p.assignment.max_goals_per_agent);
  EXPECT_FALSE(p.assignment.one_role_per_agent);
  EXPECT_TRUE(p.reorganization.least_workload);
  EXPECT_TRUE(p.reorganization.stability);
  EXPECT_EQ(p.reorganization.on_change, ReorgMode::kPartial);
  ASSERT_EQ(p.behavioural.size(), 2u);
  EXPECT_EQ(p.behavioural[0].on, "unassignable");
  EXPECT_EQ(p.behavioural[0].action, "escalate");
  EXPECT_EQ(p.behavioural[1].on, "agent_lost");
  EXPECT_EQ(p.behavioural[1].action, "log");
}

TEST(IedOrganization, EveryElementKnowsWhereItWasWritten) {
  const std::string path = source_path("config/organizations/ied.yaml");
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  auto located = [&](const SourceLocation& w) { return w.file == path && w.line > 0 && w.column > 0; };
  for (const auto& g : org.goals.goals) {
    EXPECT_TRUE(located(g.where)) << g.id.value();
    for (const auto& p : g.params) EXPECT_TRUE(located(p.where)) << g.id.value() << "." << p.name;
  }
  for (const auto& e : org.goals.events) EXPECT_TRUE(located(e.where)) << e.id.value();
  for (const auto& t : org.goals.triggers) EXPECT_TRUE(located(t.where));
  for (const auto& r : org.roles) EXPECT_TRUE(located(r.where)) << r.id.value();
  for (const auto& c : org.capabilities) EXPECT_TRUE(located(c.where)) << c.id.value();
  for (const auto& t : org.agent_types) EXPECT_TRUE(located(t.where)) << t.id.value();
  for (const auto& b : org.policies.behavioural) EXPECT_TRUE(located(b.where)) << b.on;
  // The first goal class is "- id: MonitorIEDs" on its own line, indented by four.
  const GoalClass* root = org.goals.find_goal(GoalClassId{"MonitorIEDs"});
  ASSERT_NE(root, nullptr);
  std::ifstream in(path);
  std::string line;
  for (int i = 0; i < root->where.line; ++i) std::getline(in, line);
  EXPECT_EQ(line.substr(static_cast<std::size_t>(root->where.column - 1)), "id: MonitorIEDs");
}

TEST(WildfireOrganization, UsesOrNegativeTriggerPrecedenceAndOtherRcfs) {
  const Organization org = load_org_or_die("config/organizations/wildfire.yaml");
  const GoalClass* confirm = org.goals.find_goal(GoalClassId{"ConfirmFire"});
  ASSERT_NE(confirm, nullptr);
  EXPECT_EQ(confirm->decomposition, Decomposition::kOr);
  EXPECT_TRUE(std::any_of(org.goals.triggers.begin(), org.goals.triggers.end(),
                          [](const Trigger& t) { return t.negative; }));
  ASSERT_EQ(org.goals.precedences.size(), 1u);
  EXPECT_EQ(org.goals.precedences[0].before, GoalClassId{"MarkPerimeter"});
  const Role* dropper = org.find_role(RoleId{"RetardantDropper"});
  ASSERT_NE(dropper, nullptr);
  EXPECT_EQ(dropper->rcf, RcfKind::kWeightedMean);
  EXPECT_DOUBLE_EQ(dropper->weights.at(CapabilityId{"RetardantPayload"}), 3.0);
  EXPECT_EQ(org.find_role(RoleId{"Surveyor"})->rcf, RcfKind::kMinimum);
  EXPECT_EQ(org.policies.assignment.max_goals_per_agent, 2);
  ASSERT_EQ(org.policies.assignment.pins.size(), 1u);
  EXPECT_EQ(org.policies.assignment.pins[0].agent, AgentId{"ground-station"});
  ASSERT_EQ(org.policies.assignment.role_restrictions.size(), 1u);
  EXPECT_TRUE(org.policies.assignment.role_restrictions[0].only);
  EXPECT_EQ(org.policies.reorganization.on_change, ReorgMode::kFull);
  EXPECT_DOUBLE_EQ(org.policies.reorganization.degrade_threshold, 0.5);
}

TEST(Teams, LabIsThreePatrollersAndALaptop) {
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  auto team = load_team(source_path("config/teams/lab.yaml"), org);
  ASSERT_TRUE(team) << team.error().message;
  EXPECT_EQ(team->name, "lab");
  ASSERT_EQ(team->agents.size(), 4u);
  for (const char* id : {"patroller-1", "patroller-2", "patroller-3"}) {
    const Agent* a = team->find_agent(AgentId{id});
    ASSERT_NE(a, nullptr) << id;
    EXPECT_EQ(a->types, std::vector<AgentTypeId>{AgentTypeId{"Patroller"}});
    EXPECT_DOUBLE_EQ(a->possesses.at(CapabilityId{"Movement"}), 1.0);
  }
  ASSERT_NE(team->find_agent(AgentId{"laptop"}), nullptr);
  EXPECT_EQ(team->find_agent(AgentId{"laptop"})->types, std::vector<AgentTypeId>{AgentTypeId{"Laptop"}});
}

TEST(Teams, Sim11IdentifierAndDefuserCanPatrol) {
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  auto team = load_team(source_path("config/teams/sim11.yaml"), org);
  ASSERT_TRUE(team) << team.error().message;
  ASSERT_EQ(team->agents.size(), 11u);
  const Role& patroller = *org.find_role(RoleId{"Patroller"});
  for (const auto& a : team->agents) {
    EXPECT_DOUBLE_EQ(org.rcf(a, patroller), 1.0) << a.id.value();  // Figure 7(a): all 11 patrol
  }
  const Agent* defuser = team->find_agent(AgentId{"defuser-1"});
  ASSERT_NE(defuser, nullptr);
  EXPECT_EQ(defuser->types, (std::vector<AgentTypeId>{AgentTypeId{"Defuser"}, AgentTypeId{"Laptop"}}));
  EXPECT_DOUBLE_EQ(org.rcf(*defuser, *org.find_role(RoleId{"UserInteraction"})), 1.0);
  EXPECT_DOUBLE_EQ(org.rcf(*defuser, *org.find_role(RoleId{"Defuser"})), 1.0);
}

TEST(Teams, OverrideReplacesTheTypeValue) {
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  auto team = parse_team(lines({"team: t", "organization: ied",
                                "agents:", "  - {id: p1, types: [Patroller], possesses: {Movement: 0.25}}"}),
                         "t.yaml", org);
  ASSERT_TRUE(team) << team.error().message;
  EXPECT_DOUBLE_EQ(team->agents[0].possesses.at(CapabilityId{"Movement"}), 0.25);
  EXPECT_DOUBLE_EQ(team->agents[0].possesses.at(CapabilityId{"Communication"}), 1.0);
  EXPECT_EQ(team->agents[0].where.line, 4);
  EXPECT_EQ(team->agents[0].where.column, 5);
}

TEST(Teams, PolicyAgentMissingFromTheTeamIsAWarning) {
  const Organization org = load_org_or_die("config/organizations/wildfire.yaml");
  std::vector<Diagnostic> warnings;
  auto team = parse_team(
      lines({"team: small", "organization: wildfire", "agents:", "  - {id: scout-1, types: [ScoutDrone]}"}),
      "small.yaml", org, &warnings);
  ASSERT_TRUE(team) << team.error().message;
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].severity, Diagnostic::Severity::kWarning);
  EXPECT_THAT(warnings[0].message, HasSubstr("ground-station"));
  EXPECT_GT(warnings[0].where.line, 0);
}

// --- objects: one object per physical thing ------------------------------------------------------

std::string ied_text() {
  std::ifstream f{std::string{CADRE_SOURCE_DIR} + "/config/organizations/ied.yaml"};
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string ied_with_objects(const std::string& section) {
  std::string text = ied_text();
  const auto from = text.find("objects:");
  const auto to = text.find("\nroles:");
  if (from == std::string::npos || to == std::string::npos) return "ied.yaml has no objects section";
  return text.substr(0, from) + section + text.substr(to);
}

std::string objects_error(const std::string& section) {
  auto org = parse_organization(ied_with_objects(section), "ied.yaml");
  return org ? std::string{"(parsed without error)"} : org.error().message;
}

TEST(Organization, TheIedOrganizationNamesItsObjectReports) {
  auto org = parse_organization(ied_text(), "ied.yaml");
  ASSERT_TRUE(org) << org.error().message;
  ASSERT_TRUE(org->objects);
  EXPECT_EQ(org->objects->report, EventClassId{"identify"});
  EXPECT_EQ(org->objects->id_param, "object");
  EXPECT_EQ(org->objects->position_param, "position");
  EXPECT_DOUBLE_EQ(org->objects->gate_m, 3.0);
  EXPECT_EQ(org->objects->sigma_param, "position_sigma");
  EXPECT_DOUBLE_EQ(org->policies.reorganization.balance_tolerance, 0.1);
}

TEST(Organization, TheSigmaParameterAndTheBalanceToleranceAreRead) {
  EXPECT_EQ(objects_error("objects: {report: identify, id_param: object, position_param: position, sigma_param: s1}\n"),
            "(parsed without error)");
  EXPECT_THAT(objects_error("objects: {report: identify, id_param: object, position_param: position, sigma_param: object}\n"),
              HasSubstr("'sigma_param' of 'objects': parameter 'object' of event 'identify' is not a real"));
  const auto with_tolerance = [](const std::string& value) {
    std::string text = ied_text();
    const auto at = text.find("    stability: true");
    return at == std::string::npos ? text : text.insert(at, "    balance_tolerance: " + value + "\n");
  };
  auto org = parse_organization(with_tolerance("0.25"), "ied.yaml");
  ASSERT_TRUE(org) << org.error().message;
  EXPECT_DOUBLE_EQ(org->policies.reorganization.balance_tolerance, 0.25);
  auto bad = parse_organization(with_tolerance("1.5"), "ied.yaml");
  ASSERT_FALSE(bad);
  EXPECT_THAT(bad.error().message,
              HasSubstr("balance_tolerance is '1.5', which is out of range, expected a real number in [0, 1]"));
}

TEST(BadOrganization, AnObjectsSectionMustNameAReportEventWithAStringIdAndAPointPosition) {
  EXPECT_EQ(objects_error("objects: {report: identify, id_param: object, position_param: position}\n"),
            "(parsed without error)");
  EXPECT_THAT(objects_error("objects: {report: identfy, id_param: object, position_param: position}\n"),
              HasSubstr("did you mean 'identify'?"));
  EXPECT_THAT(objects_error("objects: {report: identify, id_param: position, position_param: position}\n"),
              HasSubstr("'id_param' of 'objects': parameter 'position' of event 'identify' is not a string"));
  EXPECT_THAT(objects_error("objects: {report: identify, id_param: object, position_param: where}\n"),
              HasSubstr("'position_param' of 'objects': event 'identify' has no parameter 'where'"));
  EXPECT_THAT(objects_error("objects: {report: identify, id_param: object, position_param: position, gate_m: 0}\n"),
              HasSubstr("gate_m is 0, expected a distance in metres above 0"));
  EXPECT_THAT(objects_error("objects: {report: identify, id_param: object}\n"),
              HasSubstr("missing key 'position_param'"));
  EXPECT_THAT(objects_error("objects: {report: identify, id_param: object, position_param: position, gate: 2}\n"),
              HasSubstr("unknown key 'gate'"));
}

// --- bad organizations: one per class of mistake --------------------------------------------------

TEST(BadOrganization, MiniOrganizationIsGood) {
  EXPECT_EQ(org_error(mini_org()), "(parsed without error)");
}

TEST(Organization, ValidateWarningsAreHandedBackAndDoNotFailTheLoad) {
  std::vector<Diagnostic> warnings;
  auto org = parse_organization(mini_org(16, "  - {id: Planner, requires: [Communication], achieves: {}}"),
                                "org.yaml", &warnings);
  ASSERT_TRUE(org) << org.error().message;
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(
      to_string(warnings[0]),
      "org.yaml:11:7: warning: leaf goal 'Plan' is achieved by no role: it will always be unassignable");
}

TEST(BadOrganization, UnknownTopLevelKeySuggestsTheClosest) {
  const std::string msg = org_error(mini_org(18, "agent_type:"));
  EXPECT_THAT(msg,
              HasSubstr("org.yaml:18:1: error: unknown key 'agent_type' in the organization file, expected "
                        "one of: organization, description, capabilities, events, goals, roles, agent_types, "
                        "policies, objects, console; did you mean 'agent_types'?"));
  EXPECT_THAT(msg, HasSubstr("org.yaml:1:1: error: missing key 'agent_types' in the organization file"));
}

TEST(BadOrganization, UnknownKeyInAGoalClassNamesTheAllowedKeys) {
  const std::string msg = org_error(mini_org(11, "    - {id: Plan, decompositon: and}"));
  EXPECT_THAT(
      msg, StartsWith("org.yaml:11:18: error: unknown key 'decompositon' in goal class 'Plan', expected one "
                      "of: id, params, decomposition, children, description; did you mean 'decomposition'?"));
}

TEST(BadOrganization, MissingRequiredKey) {
  const std::string msg = org_error(mini_org(16, "  - {id: Planner, requires: [Communication]}"));
  EXPECT_THAT(msg,
              StartsWith("org.yaml:16:5: error: missing key 'achieves' in role 'Planner', expected a map "
                         "'leaf goal class: value in [0, 1]'"));
}

TEST(BadOrganization, WrongTypeSaysWhatWasExpected) {
  const std::string msg =
      org_error(mini_org(16, "  - {id: Planner, requires: Communication, achieves: {Plan: 1.0}}"));
  EXPECT_THAT(msg,
              StartsWith("org.yaml:16:29: error: 'requires' of role 'Planner' is 'Communication', expected a "
                         "list of capability names"));
}

TEST(BadOrganization, AchievesOutOfRange) {
  const std::string msg =
      org_error(mini_org(16, "  - {id: Planner, requires: [Communication], achieves: {Plan: 1.5}}"));
  EXPECT_THAT(
      msg, StartsWith("org.yaml:16:63: error: the value of 'Plan' in 'achieves' of role 'Planner' is '1.5', "
                      "which is out of range, expected a real number in [0, 1]"));
}

TEST(BadOrganization, PossessesOutOfRange) {
  const std::string msg =
      org_error(mini_org(19, "  - {id: Robot, possesses: {Communication: -0.1, Movement: 1.0}}"));
  EXPECT_THAT(msg, StartsWith("org.yaml:19:44: error:"));
  EXPECT_THAT(msg, HasSubstr("expected a real number in [0, 1]"));
}

TEST(BadOrganization, NonFiniteNumber) {
  const std::string msg =
      org_error(mini_org(19, "  - {id: Robot, possesses: {Communication: .nan, Movement: 1.0}}"));
  EXPECT_THAT(msg,
              StartsWith("org.yaml:19:44: error: the value of 'Communication' in 'possesses' of agent type "
                         "'Robot' is '.nan', which is not a finite number, expected a finite real number"));
  EXPECT_THAT(org_error(mini_org(19, "  - {id: Robot, possesses: {Communication: 1e999, Movement: 1.0}}")),
              HasSubstr("not a finite number"));
}

TEST(BadOrganization, QuotedNumberIsAString) {
  const std::string msg =
      org_error(mini_org(19, "  - {id: Robot, possesses: {Communication: '1.0', Movement: 1.0}}"));
  EXPECT_THAT(msg, StartsWith("org.yaml:19:44: error:"));
  EXPECT_THAT(msg, HasSubstr("is the quoted string '1.0', expected a real number"));
}

TEST(BadOrganization, UnknownCapabilitySuggestsTheClosest) {
  const std::string msg = org_error(
      mini_org(17, "  - {id: Patroller, requires: [Communication, Movment], achieves: {Patrol: 1.0}}"));
  EXPECT_THAT(
      msg, StartsWith("org.yaml:17:47: error: unknown capability 'Movment', expected one of: Communication, "
                      "Movement; did you mean 'Movement'?"));
}

TEST(BadOrganization, UnknownNameWithoutACloseOneListsTheKnownOnes) {
  const std::string msg = org_error(mini_org(14, "    - {from: Plan, to: Patrol, on: survey}"));
  EXPECT_THAT(msg,
              StartsWith("org.yaml:14:36: error: unknown event class 'survey', expected one of: patrol"));
  EXPECT_THAT(msg, Not(HasSubstr("did you mean")));
}

TEST(BadOrganization, UnknownGoalClassInATrigger) {
  const std::string msg = org_error(mini_org(14, "    - {from: plan, to: Patrol, on: patrol}"));
  EXPECT_THAT(msg,
              StartsWith("org.yaml:14:14: error: unknown goal class 'plan', expected one of: Patrol, Plan, "
                         "Root; did you mean 'Plan'?"));
}

TEST(BadOrganization, UnknownChildAndRoot) {
  EXPECT_THAT(org_error(mini_org(10, "    - {id: Root, decomposition: and, children: [Plan, Patrl]}")),
              StartsWith("org.yaml:10:55: error: unknown goal class 'Patrl', expected one of: Patrol, Plan, "
                         "Root; did you mean 'Patrol'?"));
  EXPECT_THAT(
      org_error(mini_org(8, "  root: Rot")),
      StartsWith("org.yaml:8:9: error: unknown goal class 'Rot', expected one of: Patrol, Plan, Root; did "
                 "you mean 'Root'?"));
}

TEST(BadOrganization, DuplicateIdNamesTheFirstDeclaration) {
  const std::string msg = org_error(mini_org(4, "  - {id: Movement}"));
  EXPECT_THAT(
      msg, StartsWith("org.yaml:4:10: error: duplicate capability id 'Movement' (first declared at line 3, "
                      "column 10), expected a unique id"));
}

TEST(BadOrganization, DuplicateKeyInAMap) {
  const std::string msg =
      org_error(mini_org(19, "  - {id: Robot, possesses: {Movement: 1.0, Movement: 0.5}}"));
  EXPECT_THAT(
      msg, StartsWith("org.yaml:19:44: error: duplicate key 'Movement' in 'possesses' of agent type 'Robot' "
                      "(first at line 19, column 29), expected each key at most once"));
}

TEST(BadOrganization, UnknownParamType) {
  const std::string msg =
      org_error(mini_org(12, "    - {id: Patrol, params: {area_id: string, area: polygone}}"));
  EXPECT_THAT(
      msg, StartsWith("org.yaml:12:52: error: the type of parameter 'area' is 'polygone', expected one of: "
                      "bool, int, real, string, point, polygon; did you mean 'polygon'?"));
}

TEST(BadOrganization, DecompositionMustMatchChildren) {
  EXPECT_THAT(org_error(mini_org(11, "    - {id: Plan, decomposition: or}")),
              StartsWith("org.yaml:11:18: error: goal class 'Plan' has a decomposition but no children"));
  EXPECT_THAT(org_error(mini_org(10, "    - {id: Root, children: [Plan, Patrol]}")),
              StartsWith("org.yaml:10:7: error: missing key 'decomposition' in goal class 'Root', which has "
                         "children, expected 'decomposition: and' or 'decomposition: or'"));
}

TEST(BadOrganization, AchievingANonLeafIsRejected) {
  EXPECT_THAT(
      org_error(mini_org(16, "  - {id: Planner, requires: [Communication], achieves: {Root: 1.0}}")),
      StartsWith("org.yaml:16:57: error: role 'Planner' achieves 'Root', which has children, expected a "
                 "leaf goal class"));
}

TEST(BadOrganization, WeightsNeedWeightedMean) {
  EXPECT_THAT(
      org_error(mini_org(16,
                         "  - {id: Planner, requires: [Communication], achieves: {Plan: 1.0}, weights: "
                         "{Communication: 2}}")),
      StartsWith("org.yaml:16:69: error: role 'Planner' has weights but its rcf is 'mean', expected 'rcf: "
                 "weighted_mean' with weights, or no weights"));
  EXPECT_THAT(
      org_error(mini_org(16,
                         "  - {id: Planner, requires: [Communication], achieves: {Plan: 1.0}, rcf: "
                         "weighted_mean, weights: {Movement: 2}}")),
      StartsWith("org.yaml:16:99: error: role 'Planner' weights 'Movement', which it does not require, "
                 "expected one of: Communication"));
  EXPECT_THAT(org_error(mini_org(16,
                                 "  - {id: Planner, requires: [Communication], achieves: {Plan: 1.0}, rcf: "
                                 "median}")),
              HasSubstr("expected one of: mean, minimum, geometric_mean, weighted_mean"));
}

TEST(BadOrganization, BadIdentifier) {
  EXPECT_THAT(
      org_error(mini_org(3, "  - {id: Move ment}")),
      StartsWith("org.yaml:3:10: error: the id of a capability is 'Move ment', expected a name of letters, "
                 "digits and '_'"));
}

TEST(BadOrganization, PoliciesAreChecked) {
  auto with_policies = [](std::initializer_list<std::string_view> extra) {
    std::string text = mini_org();
    for (auto l : extra) text += std::string(l) + "\n";
    return text;
  };
  // Line 20 is the first line after the mini organization.
  EXPECT_THAT(
      org_error(with_policies({"policies:", "  assignment: {max_goals_per_agent: 0}"})),
      StartsWith("org.yaml:21:37: error: max_goals_per_agent is 0, expected an integer of at least 1"));
  EXPECT_THAT(
      org_error(with_policies({"policies:", "  reorganization: {on_change: parital}"})),
      StartsWith("org.yaml:21:31: error: on_change is 'parital', expected one of: partial, full; did you "
                 "mean 'partial'?"));
  EXPECT_THAT(
      org_error(with_policies({"policies:", "  reorganization: {degrade_threshold: 2}"})),
      StartsWith("org.yaml:21:39: error: degrade_threshold is '2', which is out of range, expected a real "
                 "number in [0, 1]"));
  EXPECT_THAT(org_error(with_policies({"policies:", "  behavioural: [{on: unasignable, action: escalate}]"})),
              StartsWith("org.yaml:21:22: error: a behavioural policy on 'unasignable', expected one of: "
                         "unassignable, agent_lost, reorganized, patrol; did you mean 'unassignable'?"));
  EXPECT_THAT(
      org_error(with_policies(
          {"policies:", "  assignment: {role_restrictions: [{role: Patroler, types: [Robot]}]}"})),
      StartsWith("org.yaml:21:43: error: unknown role 'Patroler', expected one of: Patroller, Planner; did "
                 "you mean 'Patroller'?"));
  EXPECT_THAT(org_error(with_policies({"policies:",
                                       "  assignment: {pins: [{goal: Patrol, match: {area_id: [1, 2]}, "
                                       "agent: r1}]}"})),
              StartsWith("org.yaml:21:55: error: parameter 'area_id' is a list, expected a string"));
  EXPECT_THAT(org_error(with_policies(
                  {"policies:", "  assignment: {pins: [{goal: Patrol, match: {area: 3}, agent: r1}]}"})),
              StartsWith("org.yaml:21:52: error: parameter 'area' is '3', expected a polygon"));
  auto good = parse_organization(
      with_policies({"policies:", "  assignment: {pins: [{goal: Patrol, match: {area_id: A}, agent: r1}]}"}),
      "org.yaml");
  ASSERT_TRUE(good) << good.error().message;
  ASSERT_EQ(good->policies.assignment.pins.size(), 1u);
  EXPECT_EQ(std::get<std::string>(good->policies.assignment.pins[0].match.at("area_id")), "A");
  EXPECT_EQ(good->policies.assignment.pins[0].where.line, 21);
}

TEST(BadOrganization, ModelRuleErrorsFromValidateCarryTheirLocation) {
  // A precedence cycle is a GMoDS rule that validate() checks, after the loader.
  auto ls = mini_org_lines();
  ls.insert(ls.begin() + 14,
            "  precedes: [{before: Patrol, after: Plan}, {before: Plan, after: Patrol}]");  // line 15
  std::string text;
  for (const auto& l : ls) text += l + "\n";
  const std::string msg = org_error(text);
  EXPECT_THAT(msg, HasSubstr("org.yaml:15:14: error: precedence cycle through 'Patrol' -> 'Plan'"));
  EXPECT_THAT(
      org_error(mini_org(14, "    - {from: Plan, to: Root, on: patrol}")),
      HasSubstr("org.yaml:14:7: error: the root 'Root' is created by the initial trigger and cannot be "
                "triggered"));
}

TEST(BadOrganization, YamlSyntaxErrorHasALocation) {
  const std::string msg = org_error(mini_org(3, "  - {id: Movement"));
  EXPECT_THAT(msg, AllOf(StartsWith("org.yaml:"), HasSubstr(": error: YAML syntax error: "),
                         HasSubstr("expected well-formed YAML")));
  EXPECT_THAT(org_error("a: [1, 2\n"),
              StartsWith("org.yaml:2:1: error: YAML syntax error: end of sequence flow not found"));
  EXPECT_EQ(org_error("organization: x\ndescription: Paper section 5, the lab (Figure 6): five areas\n"),
            "org.yaml:2:49: error: YAML syntax error: illegal map value, expected well-formed YAML (an "
            "unquoted value "
            "that contains ': ' starts a map there: put the value in quotes)");
}

TEST(BadOrganization, EmptyFileAndOtherTopLevels) {
  EXPECT_THAT(org_error(""), StartsWith("org.yaml: error: the file is empty, expected a map with the key "
                                        "'organization'"));
  EXPECT_THAT(org_error("# only a comment\n"), StartsWith("org.yaml: error: the file is empty"));
  EXPECT_THAT(org_error("- a\n- b\n"),
              StartsWith("org.yaml:1:1: error: the top level is a list, expected a map"));
  EXPECT_THAT(
      org_error(mini_org() + "---\norganization: two\n"),
      StartsWith("org.yaml:20:1: error: a second YAML document starts here, expected one document per file"));
}

TEST(BadOrganization, ErrorsAreCappedAt20Lines) {
  std::string text = "organization: many\ncapabilities:\n";
  for (int i = 0; i < 50; ++i) text += "  - {id: C" + std::to_string(i) + ", colour: red}\n";
  const std::string msg = org_error(text);
  EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 20);
  EXPECT_THAT(msg, HasSubstr("more errors not shown"));
}

TEST(BadOrganization, FileLargerThan4MiBIsTooLarge) {
  const std::string text =
      "organization: big\ndescription: \"" + std::string(std::size_t{4} << 20, 'x') + "\"\n";
  auto org = parse_organization(text, "big.yaml");
  ASSERT_FALSE(org);
  EXPECT_EQ(org.error().code, ErrorCode::kTooLarge);
  EXPECT_THAT(org.error().message,
              StartsWith("big.yaml: error: the file is 4194338 bytes, expected at most 4194304"));
}

TEST(BadOrganization, MoreThan256GoalClassesIsTooLarge) {
  std::string text =
      "organization: wide\ncapabilities: []\nroles: []\nagent_types: []\ngoals:\n  root: g0\n  classes:\n";
  for (int i = 0; i < 257; ++i) text += "    - {id: g" + std::to_string(i) + "}\n";
  auto org = parse_organization(text, "wide.yaml");
  ASSERT_FALSE(org);
  EXPECT_EQ(org.error().code, ErrorCode::kTooLarge);
  EXPECT_THAT(org.error().message,
              StartsWith("wide.yaml:8:5: error: 'classes' has 257 entries, expected at most 256"));
}

TEST(BadOrganization, MissingFileIsAnIoError) {
  auto org = load_organization("/nonexistent/cadre/ied.yaml");
  ASSERT_FALSE(org);
  EXPECT_EQ(org.error().code, ErrorCode::kIo);
  EXPECT_THAT(org.error().message, StartsWith("/nonexistent/cadre/ied.yaml: error: cannot open the file"));
  auto dir = load_organization(CADRE_SOURCE_DIR);
  ASSERT_FALSE(dir);
  EXPECT_EQ(dir.error().code, ErrorCode::kIo);
}

// --- hostile YAML: must fail cleanly and fast -----------------------------------------------------

TEST(HostileYaml, AliasFanOutHitsTheNodeBudget) {
  // Step 1 holds a 1000-point polygon; 3000 more steps are aliases of step 1. Expanded, that is
  // about 9 million nodes from 30 kB of text: the node budget stops it.
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  std::string poly = "[";
  for (int i = 0; i < 1000; ++i) poly += (i ? ", [" : "[") + std::to_string(i) + ", 0]";
  poly += "]";
  std::string text =
      "scenario: s\nsteps:\n  - &s {achieved: {class: PatrolArea, params: {area: " + poly + "}}}\n";
  for (int i = 0; i < 3000; ++i) text += "  - *s\n";
  auto s = parse_scenario(text, "bomb.yaml", org);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kTooLarge);
  EXPECT_THAT(s.error().message, HasSubstr("error: the document expands to more than 2097152 nodes"));
}

TEST(HostileYaml, SelfReferenceDoesNotLoop) {
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  auto s = parse_scenario(
      "scenario: s\nsteps:\n  - {event: monitor, goal: {class: InteractWithUser}, params: "
      "{area: &a [*a, *a, *a]}}\n",
      "self.yaml", org);
  ASSERT_FALSE(s);
  EXPECT_THAT(s.error().message,
              HasSubstr("point 1 of parameter 'area' is a list of 3 items, expected a point [x, y]"));
}

TEST(HostileYaml, DeepNestingIsASyntaxError) {
  const std::string deep = "organization: [" + std::string(100000, '[') + "\n";
  auto o = parse_organization(deep, "deep.yaml");
  ASSERT_FALSE(o);
  EXPECT_THAT(o.error().message, HasSubstr("deep.yaml:"));
  std::string block = "organization:\n";
  for (int i = 0; i < 5000; ++i) block += "- ";
  block += "x\n";
  auto b = parse_organization(block, "deep.yaml");
  ASSERT_FALSE(b);
}

// Found by config_fuzz: yaml-cpp put a raw newline into its message for a NUL byte, which broke
// the one-line-per-error format.
TEST(HostileYaml, YamlCppMessagesStayOnOneLine) {
  static constexpr char kText[] = "organization: a\0\nx: 1\n";
  auto o = parse_organization(std::string_view(kText, sizeof kText - 1), "nul.yaml");
  ASSERT_FALSE(o);
  EXPECT_EQ(
      o.error().message,
      "nul.yaml:2:1: error: YAML syntax error: unknown escape character: \\x0a, expected well-formed YAML");
}

// Found by config_fuzz: yaml-cpp 0.7's LoadAll never returns on a stray ',' at block level.
TEST(HostileYaml, StrayCommaIsASyntaxErrorNotAHang) {
  EXPECT_EQ(org_error(", a\n"),
            "org.yaml:1:1: error: YAML syntax error: ',' cannot start a value here, expected "
            "well-formed YAML (a ',' belongs inside [...] or {...})");
  EXPECT_THAT(org_error("organization: x\n, b\n"),
              StartsWith("org.yaml:2:1: error: YAML syntax error: end of map not found"));
  EXPECT_THAT(org_error("- a\n, b\n"), StartsWith("org.yaml:2:1: error: YAML syntax error"));
  EXPECT_THAT(org_error("---\n,\n"), StartsWith("org.yaml:2:1: error: YAML syntax error"));
}

TEST(HostileYaml, ControlCharactersAreEscapedInMessages) {
  auto o = parse_organization(std::string("organization: \"a\\x01b\"\n"), "ctl.yaml");
  ASSERT_FALSE(o);
  EXPECT_THAT(o.error().message, HasSubstr("'a\\x01b'"));
}

// --- teams -----------------------------------------------------------------------------------------

TEST(BadTeam, UnknownTypeAndCapabilitySuggest) {
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  auto t = parse_team(lines({"team: t", "organization: ied",
                             "agents:", "  - {id: p1, types: [Patroler], possesses: {Movment: 0.5}}"}),
                      "t.yaml", org);
  ASSERT_FALSE(t);
  EXPECT_THAT(t.error().message,
              HasSubstr("t.yaml:4:22: error: unknown agent type 'Patroler', expected one of: "
                        "Defuser, Identifier, Laptop, Patroller; did you mean 'Patroller'?"));
  EXPECT_THAT(t.error().message, HasSubstr("t.yaml:4:45: error: unknown capability 'Movment'"));
  EXPECT_THAT(t.error().message, HasSubstr("did you mean 'Movement'?"));
}

TEST(BadTeam, OverrideOutOfRange) {
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  auto t = parse_team(lines({"team: t", "organization: ied",
                             "agents:", "  - {id: p1, types: [Patroller], possesses: {Movement: 1.01}}"}),
                      "t.yaml", org);
  ASSERT_FALSE(t);
  EXPECT_THAT(t.error().message,
              StartsWith("t.yaml:4:56: error: possesses 'Movement' of agent 'p1' is '1.01', which "
                         "is out of range, expected a real number in [0, 1]"));
}

TEST(BadTeam, DuplicateAgentMissingTypesAndWrongOrganization) {
  const Organization org = load_org_or_die("config/organizations/ied.yaml");
  auto dup = parse_team(lines({"team: t", "organization: ied", "agents:", "  - {id: p1, types: [Patroller]}",
                               "  - {id: p1, types: [Laptop]}"}),
                        "t.yaml", org);
  ASSERT_FALSE(dup);
  EXPECT_THAT(dup.error().message,
              StartsWith("t.yaml:5:10: error: duplicate agent id 'p1' (first declared at line 4, "
                         "column 10), expected a unique id"));
  auto missing =
      parse_team(lines({"team: t", "organization: ied", "agents:", "  - {id: p1}"}), "t.yaml", org);
  ASSERT_FALSE(missing);
  EXPECT_THAT(missing.error().message, StartsWith("t.yaml:4:5: error: missing key 'types' in agent 'p1'"));
  auto other =
      parse_team(lines({"team: t", "organization: wildfire", "agents:", "  - {id: p1, types: [Patroller]}"}),
                 "t.yaml", org);
  ASSERT_FALSE(other);
  EXPECT_EQ(other.error().message,
            "t.yaml:2:15: error: the team is for organization 'wildfire', expected 'ied' (the "
            "organization it is loaded with)");
}

// --- scenarios -------------------------------------------------------------------------------------

class ScenarioTest : public ::testing::Test {
 protected:
  void SetUp() override {
    org_ = load_org_or_die("config/organizations/ied.yaml");
    auto team = load_team(source_path("config/teams/lab.yaml"), org_);
    ASSERT_TRUE(team) << team.error().message;
    team_ = *team;
  }
  std::string error_of(const std::string& text) {
    auto s = parse_scenario(text, "s.yaml", org_, &team_);
    if (s) return "(parsed without error)";
    EXPECT_EQ(s.error().code, ErrorCode::kInvalidInput);
    return s.error().message;
  }
  std::string one_step(std::string_view step) { return lines({"scenario: s", "steps:", step}); }
  Organization org_;
  Team team_;
};

TEST_F(ScenarioTest, EveryStepKindParses) {
  const std::string text = lines({
      "scenario: every-kind",
      "description: one step of each kind",
      "steps:",
      "  - {event: monitor, goal: {class: InteractWithUser}, params: {area: [[0, 0], [50, 0], [50, 30], [0, "
      "30]]},",
      "     label: operator monitors the crossing}",
      "  - {event: patrol, goal: {class: DivideArea}, params: {area_id: A, area: [[0, 0], [10, 0], [10, "
      "30]]}}",
      "  - {achieved: {class: PatrolArea, params: {area_id: A}}}",
      "  - {failed: {id: 7}}",
      "  - {agent_lost: patroller-1}",
      "  - {agent_added: {id: patroller-4, types: [Patroller], possesses: {Movement: 0.8}}}",
      "  - {possesses: {agent: patroller-2, capability: Movement, value: 0.0}}",
      "  - {command: decommission, agent: patroller-3}",
      "  - {command: readmit, agent: patroller-3}",
      "  - {command: pin, goal: {class: PatrolArea, params: {area_id: A}}, agent: patroller-4}",
      "  - {command: unpin, goal: {class: PatrolArea, params: {area_id: A}}}",
      "  - {command: forbid, role: Patroller, agent: laptop}",
      "  - {command: allow, role: Patroller, agent: laptop}",
      "  - {event: identify, goal: PatrolArea, params: {object: obj-1, position: [12.5, -3]}}",
  });
  auto s = parse_scenario(text, "s.yaml", org_, &team_);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->name, "every-kind");
  EXPECT_EQ(s->description, "one step of each kind");
  ASSERT_EQ(s->steps.size(), 14u);
  using K = ScenarioStep::Kind;
  const auto& st = s->steps;
  EXPECT_EQ(st[0].kind, K::kEvent);
  EXPECT_EQ(st[0].event, EventClassId{"monitor"});
  EXPECT_EQ(st[0].goal.cls, GoalClassId{"InteractWithUser"});
  EXPECT_EQ(std::get<Polygon>(st[0].params.at("area")).size(), 4u);
  EXPECT_EQ(st[0].label, "operator monitors the crossing");
  EXPECT_EQ(st[0].where.line, 4);
  EXPECT_EQ(st[0].where.column, 5);
  EXPECT_EQ(std::get<std::string>(st[1].params.at("area_id")), "A");
  EXPECT_EQ(st[2].kind, K::kAchieved);
  EXPECT_EQ(st[2].goal.cls, GoalClassId{"PatrolArea"});
  EXPECT_EQ(std::get<std::string>(st[2].goal.match.at("area_id")), "A");
  EXPECT_EQ(st[3].kind, K::kFailed);
  ASSERT_TRUE(st[3].goal.id);
  EXPECT_EQ(st[3].goal.id->value, 7u);
  EXPECT_FALSE(st[3].goal.cls);
  EXPECT_EQ(st[4].kind, K::kAgentLost);
  EXPECT_EQ(st[4].agent, AgentId{"patroller-1"});
  EXPECT_EQ(st[5].kind, K::kAgentAdded);
  EXPECT_EQ(st[5].new_agent.id, AgentId{"patroller-4"});
  EXPECT_DOUBLE_EQ(st[5].new_agent.possesses.at(CapabilityId{"Movement"}), 0.8);
  EXPECT_DOUBLE_EQ(st[5].new_agent.possesses.at(CapabilityId{"SuspiciousObjectDetection"}), 1.0);
  EXPECT_EQ(st[6].kind, K::kPossesses);
  EXPECT_EQ(st[6].agent, AgentId{"patroller-2"});
  EXPECT_EQ(st[6].capability, CapabilityId{"Movement"});
  EXPECT_DOUBLE_EQ(st[6].value, 0.0);
  EXPECT_EQ(st[7].kind, K::kCommand);
  EXPECT_EQ(st[7].command, "decommission");
  EXPECT_EQ(st[7].agent, AgentId{"patroller-3"});
  EXPECT_EQ(st[8].command, "readmit");
  EXPECT_EQ(st[9].command, "pin");
  EXPECT_EQ(st[9].agent, AgentId{"patroller-4"});  // added by step 6
  EXPECT_EQ(st[9].goal.cls, GoalClassId{"PatrolArea"});
  EXPECT_EQ(st[10].command, "unpin");
  EXPECT_EQ(st[11].command, "forbid");
  EXPECT_EQ(st[11].role, RoleId{"Patroller"});
  EXPECT_EQ(st[12].command, "allow");
  EXPECT_EQ(st[13].goal.cls, GoalClassId{"PatrolArea"});  // the shorthand `goal: PatrolArea`
  EXPECT_EQ(std::get<Point>(st[13].params.at("position")), (Point{12.5, -3.0}));
}

TEST_F(ScenarioTest, UnknownStepKindIsRejected) {
  EXPECT_EQ(
      error_of(one_step("  - {agent_los: patroller-1}")),
      "s.yaml:3:6: error: unknown key 'agent_los' in step 1, expected one of: event, achieved, failed, "
      "agent_lost, agent_added, possesses, command, label, goal, params, agent, role; did you mean "
      "'agent_lost'?\n"
      "s.yaml:3:5: error: step 1 has no step kind, expected exactly one of the keys event, achieved, failed, "
      "agent_lost, agent_added, possesses, command");
}

TEST_F(ScenarioTest, TwoKindsInOneStepAreRejected) {
  EXPECT_THAT(
      error_of(one_step("  - {agent_lost: patroller-1, achieved: {id: 3}}")),
      StartsWith("s.yaml:3:31: error: step 1 has both 'agent_lost' and 'achieved', expected exactly one step "
                 "kind per step"));
}

TEST_F(ScenarioTest, KeysOfAnotherKindAreRejected) {
  EXPECT_EQ(error_of(one_step("  - {achieved: {id: 3}, params: {area_id: A}}")),
            "s.yaml:3:25: error: key 'params' does not belong in step 1 (an 'achieved' step), expected only "
            "achieved, label");
  EXPECT_EQ(
      error_of(one_step("  - {command: unpin, goal: {id: 3}, agent: laptop}")),
      "s.yaml:3:37: error: key 'agent' does not belong in step 1 (a 'unpin' command), expected only command, "
      "goal, label");
}

TEST_F(ScenarioTest, UnknownCommandSuggests) {
  EXPECT_THAT(
      error_of(one_step("  - {command: decomission, agent: laptop}")),
      StartsWith("s.yaml:3:15: error: the command of step 1 is 'decomission', expected one of: decommission, "
                 "readmit, pin, unpin, forbid, allow; did you mean 'decommission'?"));
}

TEST_F(ScenarioTest, EventParamsAreTypedAndComplete) {
  EXPECT_THAT(
      error_of(one_step(
          "  - {event: monitor, goal: {class: InteractWithUser}, params: {area: [[0, 0], [1, 1]]}}")),
      StartsWith("s.yaml:3:70: error: parameter 'area' has 2 points, expected a polygon [[x, y], ...] of at "
                 "least 3 points"));
  EXPECT_THAT(
      error_of(one_step("  - {event: monitor, goal: {class: InteractWithUser}}")),
      StartsWith("s.yaml:3:5: error: missing parameter 'area' of event 'monitor', expected a polygon"));
  EXPECT_THAT(
      error_of(
          one_step("  - {event: identify, goal: {class: PatrolArea}, params: {object: o, position: [1, 2, "
                   "3]}}")),
      StartsWith("s.yaml:3:80: error: parameter 'position' is a list of 3 items, expected a point [x, y]"));
  EXPECT_THAT(
      error_of(one_step("  - {event: identify, goal: {class: PatrolArea}, params: {object: o, position: [1, "
                        "x]}}")),
      StartsWith("s.yaml:3:84: error: y of parameter 'position' is 'x', expected a real number"));
  EXPECT_THAT(
      error_of(
          one_step("  - {event: identify, goal: {class: PatrolArea}, params: {object: o, positon: [1, 2]}}")),
      StartsWith("s.yaml:3:70: error: unknown parameter 'positon' of event 'identify', expected one of: "
                 "object, position; did you mean 'position'?"));
}

TEST_F(ScenarioTest, EventMustBeRaisedByTheGoalItNames) {
  EXPECT_THAT(error_of(one_step(
                  "  - {event: patrol, goal: {class: InteractWithUser}, params: {area_id: A, area: [[0, "
                  "0], [1, 0], [1, 1]]}}")),
              StartsWith("s.yaml:3:27: error: no trigger on event 'patrol' reacts while pursuing goal class "
                         "'InteractWithUser', expected the goal being pursued to be of class DivideArea"));
}

TEST_F(ScenarioTest, AchievedNamesALeaf) {
  EXPECT_THAT(error_of(one_step("  - {achieved: {class: MonitorArea}}")),
              StartsWith("s.yaml:3:16: error: 'achieved' names goal class 'MonitorArea', which has children, "
                         "expected a leaf goal class"));
}

TEST_F(ScenarioTest, GoalRefsAreChecked) {
  EXPECT_THAT(
      error_of(one_step("  - {failed: {id: 0}}")),
      StartsWith("s.yaml:3:19: error: the id of the goal of step 1 is 0, expected a goal instance id of at "
                 "least 1"));
  EXPECT_THAT(
      error_of(one_step("  - {failed: {id: 2, class: PatrolArea}}")),
      StartsWith("s.yaml:3:22: error: the goal of step 1 has both 'id' and 'class', expected one of them"));
  EXPECT_THAT(error_of(one_step("  - {failed: {}}")),
              StartsWith("s.yaml:3:14: error: the goal of step 1 has neither 'id' nor 'class'"));
  EXPECT_THAT(error_of(one_step("  - {failed: {class: PatrolAreas}}")),
              StartsWith("s.yaml:3:22: error: unknown goal class 'PatrolAreas'"));
  EXPECT_THAT(error_of(one_step("  - {failed: {class: PatrolArea, params: {area_id: A, area: x}}}")),
              StartsWith("s.yaml:3:61: error: parameter 'area' is 'x', expected a polygon"));
}

TEST_F(ScenarioTest, AgentsAreCheckedAgainstTheTeam) {
  EXPECT_THAT(
      error_of(one_step("  - {agent_lost: patroller-7}")),
      StartsWith("s.yaml:3:18: error: unknown agent 'patroller-7', expected one of: laptop, patroller-1, "
                 "patroller-2, patroller-3; did you mean 'patroller-1'?"));
  EXPECT_THAT(
      error_of(one_step("  - {agent_added: {id: patroller-1, types: [Patroller]}}")),
      StartsWith("s.yaml:3:24: error: duplicate agent id 'patroller-1' (already declared before this file)"));
  EXPECT_THAT(
      error_of(one_step("  - {possesses: {agent: laptop, capability: Movement, value: 2}}")),
      StartsWith("s.yaml:3:62: error: the value of step 1 is '2', which is out of range, expected a real "
                 "number in [0, 1]"));
  EXPECT_THAT(error_of(one_step("  - {command: forbid, role: Patrol, agent: laptop}")),
              StartsWith("s.yaml:3:29: error: unknown role 'Patrol'"));
  // Without a team only the spelling of agent names is checked.
  auto s = parse_scenario(one_step("  - {agent_lost: patroller-7}"), "s.yaml", org_);
  ASSERT_TRUE(s) << s.error().message;
}

TEST_F(ScenarioTest, ALostAgentComesBackWithItsId) {
  auto s = parse_scenario(lines({"scenario: s", "steps:", "  - {agent_lost: patroller-1}",
                                 "  - {agent_added: {id: patroller-1, types: [Patroller]}}",
                                 "  - {agent_lost: patroller-1}",
                                 "  - {agent_added: {id: patroller-1, types: [Patroller], possesses: {Movement: 0.5}}}"}),
                          "s.yaml", org_, &team_);
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_EQ(s->steps.size(), 4u);
  EXPECT_EQ(s->steps[3].new_agent.id, AgentId{"patroller-1"});
  EXPECT_EQ(s->steps[3].new_agent.possesses.at(CapabilityId{"Movement"}), 0.5);
  // Back once per loss: a second agent_added is a duplicate again.
  EXPECT_THAT(error_of(lines({"scenario: s", "steps:", "  - {agent_lost: patroller-1}",
                              "  - {agent_added: {id: patroller-1, types: [Patroller]}}",
                              "  - {agent_added: {id: patroller-1, types: [Patroller]}}"})),
              StartsWith("s.yaml:5:24: error: duplicate agent id 'patroller-1'"));
}

TEST(NegativeTriggerConfig, RemovesAllIsReadAndSharingNoParameterWithoutItIsAnError) {
  const std::string org = lines({
      "organization: neg", "capabilities: [{id: C}]",
      "events: [{id: go, params: {n: int}}, {id: clear}]",
      "goals:", "  root: Root",
      "  classes:",
      "    - {id: Root, decomposition: and, children: [Watch, Go]}",
      "    - {id: Watch}", "    - {id: Go, params: {n: int}}",
      "  triggers:", "    - {from: Watch, to: Go, on: go}",
      "    - {from: Watch, to: Go, on: clear, negative: true, removes_all: true}",
      "roles: [{id: R, requires: [C], achieves: {Watch: 1.0, Go: 1.0}}]",
      "agent_types: [{id: T, possesses: {C: 1.0}}]",
  });
  std::vector<Diagnostic> warnings;
  auto ok = parse_organization(org, "neg.yaml", &warnings);
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_TRUE(warnings.empty());
  EXPECT_TRUE(ok->goals.triggers.back().removes_all);
  std::string without = org;
  without.replace(without.find(", removes_all: true"), std::string{", removes_all: true"}.size(), "");
  auto bad = parse_organization(without, "neg.yaml", nullptr);
  ASSERT_FALSE(bad);
  EXPECT_THAT(bad.error().message, ::testing::HasSubstr("shares no parameter with 'Go'"));
}

TEST_F(ScenarioTest, StepsMustBeMaps) {
  EXPECT_THAT(error_of(one_step("  - agent_lost")),
              StartsWith("s.yaml:3:5: error: step 1 is 'agent_lost', expected a map"));
  EXPECT_THAT(error_of(lines({"scenario: s"})),
              StartsWith("s.yaml:1:1: error: missing key 'steps' in the scenario file"));
}

TEST_F(ScenarioTest, MissingScenarioFileIsAnIoError) {
  auto s = load_scenario("/nonexistent/scenario.yaml", org_);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kIo);
}

}  // namespace
}  // namespace cadre::reorg::config
