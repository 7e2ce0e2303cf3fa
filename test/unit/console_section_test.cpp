// The organization file's console: section (services/reorg/config, ConsoleSection in loader.hpp):
// the two shipped organizations' sections, a file without one, and a load error naming the file,
// the key and the name for each kind of bad name (goal class, event, parameter, parameter type,
// agent type, capability, role, a missing trigger, cross-references within the section).
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "cadre/reorg/config/loader.hpp"

namespace {

using cadre::reorg::GoalClassId;
using cadre::reorg::config::OrganizationFile;
using cadre::reorg::config::parse_organization;
using cadre::reorg::config::parse_organization_file;

std::string org_path(const std::string& name) {
  return std::string{CADRE_SOURCE_DIR} + "/config/organizations/" + name + ".yaml";
}

std::string read(const std::string& path) {
  std::ifstream f{path};
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// ied.yaml with `from` replaced by `to` inside its console: section (exactly once).
std::string ied_with(const std::string& from, const std::string& to) {
  std::string text = read(org_path("ied"));
  const auto console = text.find("\nconsole:");
  EXPECT_NE(console, std::string::npos) << "ied.yaml has no console: section";
  const auto roles = text.find("\nroles:", console);
  const auto at = text.find(from, console);
  EXPECT_TRUE(at != std::string::npos && at < roles) << "'" << from << "' is not in ied.yaml's console: section";
  if (at == std::string::npos) return text;
  EXPECT_EQ(text.find(from, at + 1) > roles || text.find(from, at + 1) == std::string::npos, true)
      << "'" << from << "' is in ied.yaml's console: section twice";
  return text.replace(at, from.size(), to);
}

// The load error of `text` (as file "bad.yaml"): it must fail, on one line naming the file.
std::string load_error(const std::string& text) {
  auto f = parse_organization_file(text, "bad.yaml");
  EXPECT_FALSE(f.has_value()) << "the file loaded";
  if (f) return "";
  EXPECT_EQ(f.error().code, cadre::ErrorCode::kInvalidInput);
  EXPECT_EQ(f.error().message.rfind("bad.yaml:", 0), 0u) << f.error().message;
  // parse_organization (what cadre-reorgd uses) refuses the same file.
  EXPECT_FALSE(parse_organization(text, "bad.yaml").has_value());
  return f.error().message;
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE((haystack).find(needle), std::string::npos) << "'" << (needle) << "' not in: " << (haystack)

TEST(ConsoleSection, TheIedOrganizationsSectionNamesItsGoalsEventsAndParameters) {
  auto f = cadre::reorg::config::load_organization_file(org_path("ied"));
  ASSERT_TRUE(f.has_value()) << f.error().message;
  ASSERT_TRUE(f->console.has_value());
  const auto& c = *f->console;
  EXPECT_EQ(c.agent_type.value(), "Laptop");
  ASSERT_TRUE(c.monitor && c.objects && c.identify && c.areas && c.divide);
  EXPECT_EQ(c.monitor->goal.value(), "InteractWithUser");
  EXPECT_EQ(c.monitor->event.value(), "monitor");
  EXPECT_EQ(c.monitor->area_param, "area");
  EXPECT_TRUE(c.monitor->params.empty());
  EXPECT_EQ(c.objects->goals.size(), 4u);
  EXPECT_EQ(c.objects->positive, std::vector<GoalClassId>{GoalClassId{"DefuseIED"}});
  // Taken from the objects: section, not repeated.
  EXPECT_EQ(c.objects->id_param, "object");
  EXPECT_EQ(c.objects->position_param, "position");
  EXPECT_EQ(c.identify->goal.value(), "HumanIdentification");
  EXPECT_EQ(c.identify->answer.value(), "defuse");
  EXPECT_EQ(c.identify->answer_params, (std::vector<std::string>{"object", "position"}));
  EXPECT_EQ(c.areas->monitored, std::vector<GoalClassId>{GoalClassId{"MonitorArea"}});
  EXPECT_EQ(c.areas->name_param, "area_id");
  EXPECT_EQ(c.divide->goal.value(), "DivideArea");
  EXPECT_EQ(c.divide->event.value(), "patrol");
  EXPECT_EQ(c.divide->capability.value(), "AreaDivisionAlgorithm");
  EXPECT_EQ(c.divide->worker_capabilities.size(), 3u);  // the Patroller role's
  EXPECT_FALSE(c.where.file.empty());
}

TEST(ConsoleSection, TheWildfireOrganizationsSectionHasNoIdentifyAndNoDivide) {
  auto f = cadre::reorg::config::load_organization_file(org_path("wildfire"));
  ASSERT_TRUE(f.has_value()) << f.error().message;
  ASSERT_TRUE(f->console.has_value());
  const auto& c = *f->console;
  EXPECT_EQ(c.agent_type.value(), "GroundStation");
  ASSERT_TRUE(c.monitor.has_value());
  EXPECT_EQ(c.monitor->goal.value(), "PlanSurvey");
  EXPECT_EQ(c.monitor->event.value(), "sector");
  ASSERT_EQ(c.monitor->params.size(), 1u);
  EXPECT_EQ(std::get<std::string>(c.monitor->params.at("sector")), "operator");
  ASSERT_TRUE(c.objects.has_value());
  EXPECT_EQ(c.objects->id_param, "sector");  // wildfire has no objects: section: given here
  EXPECT_FALSE(c.identify.has_value());
  EXPECT_FALSE(c.divide.has_value());
  ASSERT_TRUE(c.areas.has_value());
  EXPECT_TRUE(c.areas->monitored.empty());
}

TEST(ConsoleSection, AFileWithoutOneLoadsWithNoSection) {
  std::string text = read(org_path("ied"));
  const auto console = text.find("\nconsole:");
  const auto roles = text.find("\nroles:", console);
  ASSERT_NE(console, std::string::npos);
  text.erase(console, roles - console);
  auto f = parse_organization_file(text, "plain.yaml");
  ASSERT_TRUE(f.has_value()) << f.error().message;
  EXPECT_FALSE(f->console.has_value());
  EXPECT_EQ(f->organization.name, "ied");
}

TEST(ConsoleSection, AnUndeclaredGoalClassIsALoadErrorWithTheKeyAndTheName) {
  const std::string e = load_error(ied_with("goal: InteractWithUser", "goal: InteractWithUsr"));
  EXPECT_CONTAINS(e, "console.monitor.goal: unknown goal class 'InteractWithUsr'");
  EXPECT_CONTAINS(e, "did you mean 'InteractWithUser'");
  EXPECT_CONTAINS(load_error(ied_with("goal: HumanIdentification", "goal: AskTheOperator")),
                  "console.identify.goal: unknown goal class 'AskTheOperator'");
  EXPECT_CONTAINS(load_error(ied_with("subareas: [PatrolArea]", "subareas: [Patrol]")),
                  "console.areas.subareas: unknown goal class 'Patrol'");
  EXPECT_CONTAINS(load_error(ied_with("positive: [DefuseIED]", "positive: [Defuse]")),
                  "console.objects.positive: unknown goal class 'Defuse'");
}

TEST(ConsoleSection, AnUndeclaredEventIsALoadError) {
  EXPECT_CONTAINS(load_error(ied_with("event: monitor", "event: watch")),
                  "console.monitor.event: unknown event class 'watch'");
  EXPECT_CONTAINS(load_error(ied_with("answer: defuse", "answer: dispose")),
                  "console.identify.answer: unknown event class 'dispose'");
  EXPECT_CONTAINS(load_error(ied_with("event: patrol", "event: search")),
                  "console.divide.event: unknown event class 'search'");
}

TEST(ConsoleSection, AParameterTheGoalOrEventDoesNotDeclareOrOfTheWrongTypeIsALoadError) {
  EXPECT_CONTAINS(load_error(ied_with("    area_param: area\n  objects:", "    area_param: region\n  objects:")),
                  "console.monitor.area_param: event 'monitor' has no parameter 'region'");
  EXPECT_CONTAINS(load_error(ied_with("positive: [DefuseIED]", "positive: [DefuseIED]\n    id_param: thing")),
                  "console.objects.id_param: goal class 'IdentifyObject' has no parameter 'thing'");
  EXPECT_CONTAINS(load_error(ied_with("positive: [DefuseIED]", "positive: [DefuseIED]\n    position_param: object")),
                  "console.objects.position_param: parameter 'object' of goal class 'IdentifyObject' is a string");
  EXPECT_CONTAINS(load_error(ied_with("    name_param: area_id\n    capability", "    name_param: area\n    capability")),
                  "console.divide.name_param: parameter 'area' of event 'patrol' is a polygon");
  EXPECT_CONTAINS(load_error(ied_with("event: monitor\n    area_param: area",
                                      "event: monitor\n    area_param: area\n    params: {area: [[0, 0], [1, 0], [1, 1]]}")),
                  "console.monitor.params: 'area' is the area_param");
}

TEST(ConsoleSection, AnUndeclaredAgentTypeCapabilityOrRoleIsALoadError) {
  EXPECT_CONTAINS(load_error(ied_with("agent_type: Laptop", "agent_type: Tablet")),
                  "console.agent_type: unknown agent type 'Tablet'");
  EXPECT_CONTAINS(load_error(ied_with("capability: AreaDivisionAlgorithm", "capability: Division")),
                  "console.divide.capability: unknown capability 'Division'");
  EXPECT_CONTAINS(load_error(ied_with("workers: Patroller", "workers: Walker")),
                  "console.divide.workers: unknown role 'Walker'");
}

TEST(ConsoleSection, AnEventTheGoalCannotRaiseIsALoadError) {
  // monitor is raised while pursuing InteractWithUser only: no trigger from MonitorArea on it.
  EXPECT_CONTAINS(load_error(ied_with("goal: InteractWithUser", "goal: MonitorArea")),
                  "console.monitor: no trigger from 'MonitorArea' on 'monitor'");
  EXPECT_CONTAINS(load_error(ied_with("answer: defuse", "answer: uncertain")),
                  "console.identify: no trigger from 'HumanIdentification' on 'uncertain'");
}

TEST(ConsoleSection, TheSectionsPartsMustAgree) {
  EXPECT_CONTAINS(load_error(ied_with("positive: [DefuseIED]", "positive: [MonitorArea]")),
                  "console.objects.positive: 'MonitorArea' is not one of console.objects.goals");
  EXPECT_CONTAINS(load_error(ied_with("goals: [IdentifyObject, MachineIdentification, HumanIdentification, DefuseIED]\n"
                                      "    positive: [DefuseIED]",
                                      "goals: [IdentifyObject, MachineIdentification, DefuseIED]\n"
                                      "    positive: [DefuseIED]")),
                  "console.identify.goal: 'HumanIdentification' is not one of console.objects.goals");
  EXPECT_CONTAINS(load_error(ied_with("  divide:", "  divider:")), "unknown key 'divider'");
}

TEST(ConsoleSection, AMonitorEventNeedsAValueForEachOfItsParameters) {
  // wildfire's sector event has a string parameter besides the area: without params: it is refused.
  std::string text = read(org_path("wildfire"));
  const std::string fixed = "    params: {sector: operator}                  # the event's other parameter\n";
  const auto at = text.find(fixed);
  ASSERT_NE(at, std::string::npos);
  text.erase(at, fixed.size());
  EXPECT_CONTAINS(load_error(text), "console.monitor: no value for parameter 'sector' of event 'sector'");
}

}  // namespace
