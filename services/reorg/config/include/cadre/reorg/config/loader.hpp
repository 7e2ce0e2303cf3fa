// cadre::reorg::config: loads organization, team and scenario YAML files into typed structs.
//
//   std::vector<Diagnostic> warnings;
//   auto org = config::load_organization("config/organizations/ied.yaml", &warnings);
//   if (!org) { fmt::print(stderr, "{}\n", org.error().message); return 2; }
//   auto team = config::load_team("config/teams/lab.yaml", *org);
//   auto run = config::load_scenario("config/scenarios/lab-run.yaml", *org, &*team);
//   auto file = config::load_organization_file("config/organizations/ied.yaml");  // + its console:
//
// The schema is config/README.md. Everything is checked here, before anything starts: unknown
// keys, missing keys, types, ranges, names (with a suggestion within edit distance 2),
// duplicates, parameter values against their declared types; then validate(Organization).
// On failure the Error (kInvalidInput; kIo for a file that cannot be read; kTooLarge beyond
// 4 MiB or an alias expansion of more than 2^21 nodes) has one line per problem, at most 20:
//   "FILE:LINE:COL: error: WHAT, expected EXPECTED"      (1-based line and column)
// Every element built carries its SourceLocation. GoalModel::link() has been called.
//
// Guarantees: the parse functions never throw, crash or loop on any input (fuzzed:
// test/fuzz/config_fuzz.cpp); work is bounded by the node budget. Deterministic.
// Thread-safety: pure functions; `org` and `team` are only read.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/reorg/goal_model.hpp"
#include "cadre/reorg/ids.hpp"
#include "cadre/reorg/organization.hpp"
#include "cadre/reorg/value.hpp"

namespace cadre::reorg::config {

struct Team {
  std::string name;
  std::string organization;  // the organization's name, checked equal when loading
  std::string description;
  std::vector<Agent> agents;  // possesses = org.type_possesses(types), then the file's overrides
  SourceLocation where;

  [[nodiscard]] const Agent* find_agent(const AgentId& id) const;
};

// A goal instance named in a scenario. Resolved when the scenario runs (exactly one live
// instance must match): by id, or by class and the parameters in `match` (a subset of the
// class's, typed as declared).
struct GoalRef {
  std::optional<GoalId> id;
  std::optional<GoalClassId> cls;
  Params match;
  SourceLocation where;
};

struct ScenarioStep {
  enum class Kind { kEvent, kAchieved, kFailed, kAgentLost, kAgentAdded, kPossesses, kCommand };
  Kind kind = Kind::kEvent;
  std::string label;
  SourceLocation where;

  EventClassId event;  // kEvent: event + params (every declared one) + goal (the instance pursued)
  Params params;
  GoalRef goal;             // kEvent, kAchieved, kFailed; kCommand pin / unpin
  AgentId agent;            // kAgentLost, kPossesses; kCommand decommission / readmit / pin / forbid / allow
  Agent new_agent;          // kAgentAdded: types and overrides, possesses filled as for team agents
  CapabilityId capability;  // kPossesses
  double value = 0;         // kPossesses, in [0, 1]
  std::string command;      // kCommand: "decommission" | "readmit" | "pin" | "unpin" | "forbid" | "allow"
  RoleId role;              // kCommand forbid / allow
};
[[nodiscard]] std::string_view to_string(ScenarioStep::Kind k);

struct Scenario {
  std::string name;
  std::string description;
  std::vector<ScenarioStep> steps;
  SourceLocation where;
};

// The organization file's optional `console:` section (config/README.md): which of the
// organization's names the operator console (operator_console/) acts on, so that no goal class,
// event or parameter name of one organization is written in the console's code. Every part is
// optional; a part left out makes the console commands that need it unavailable (the console says
// so). Every name is checked against the file when it loads (a bad name is a load error naming
// the file, the key and the name), so a loaded section never names something undeclared.
struct ConsoleSection {
  // `monitor AREA`: `event` is raised on an Active goal of class `goal` (the console's own when it
  // holds one), with the operator's polygon as `area_param` and `params` for the event's other
  // parameters (together: every parameter the event declares). A trigger from `goal` on `event`
  // exists.
  struct Monitor {
    GoalClassId goal;
    EventClassId event;
    std::string area_param;
    Params params;
  };
  // Goals whose parameters name an object (the objects view, the map's object marks): each
  // declares `id_param` (a string) and, when not empty, `position_param` (a point). A goal of a
  // `positive` class for an object makes it an IED (the wire's ObjectClass). Both names default
  // to the `objects:` section's.
  struct Objects {
    std::vector<GoalClassId> goals;
    std::vector<GoalClassId> positive;
    std::string id_param;
    std::string position_param;
  };
  // `identify OBJECT ied|inert`: an Active `goal` (one of the object goals) is a request awaiting
  // the operator. `ied` raises `answer` on it, with the goal's values of the parameters the event
  // declares (the goal declares them all, same types); `inert` reports the goal achieved.
  struct Identify {
    GoalClassId goal;
    EventClassId answer;
    std::vector<std::string> answer_params;  // the parameters `answer` declares (filled by the loader)
  };
  // The map: the polygon `area_param` of `monitored` goals is the monitored area, of `subareas`
  // goals (not final) lettered subareas, named by their `name_param` ("" none).
  struct Areas {
    std::vector<GoalClassId> monitored;
    std::vector<GoalClassId> subareas;
    std::string area_param;
    std::string name_param;
  };
  // The console's agent as area divider: a `goal` assigned to it (with polygon `area_param`) is
  // split into strips, one `event` per strip (its `area_param` polygon and `name_param` string:
  // A, B, C, ...), then reported achieved. The strips: one per live agent that possesses every
  // capability the role `workers` requires (`worker_capabilities`). With --no-divide the console
  // announces `capability` as 0. A trigger from `goal` on `event` exists.
  struct Divide {
    GoalClassId goal;
    EventClassId event;
    std::string area_param;
    std::string name_param;
    CapabilityId capability;
    RoleId workers;
    std::vector<CapabilityId> worker_capabilities;
  };

  AgentTypeId agent_type;  // the type the console's agent announces ("": the console announces none)
  std::optional<Monitor> monitor;
  std::optional<Objects> objects;
  std::optional<Identify> identify;  // only with objects
  std::optional<Areas> areas;
  std::optional<Divide> divide;
  SourceLocation where;
};

// An organization file: the organization and its console section (nullopt: the file has none).
struct OrganizationFile {
  Organization organization;
  std::optional<ConsoleSection> console;
};

// validate(org)'s warnings go to `warnings` when given (errors fail the load). The `console:`
// section is checked by these too (a bad one fails the load); load_organization_file keeps it.
[[nodiscard]] Result<Organization> load_organization(const std::string& path,
                                                     std::vector<Diagnostic>* warnings = nullptr);
[[nodiscard]] Result<Organization> parse_organization(std::string_view yaml_text,
                                                      const std::string& file_name,
                                                      std::vector<Diagnostic>* warnings = nullptr);

[[nodiscard]] Result<OrganizationFile> load_organization_file(const std::string& path,
                                                             std::vector<Diagnostic>* warnings = nullptr);
[[nodiscard]] Result<OrganizationFile> parse_organization_file(std::string_view yaml_text,
                                                              const std::string& file_name,
                                                              std::vector<Diagnostic>* warnings = nullptr);

// `warnings`: agents named by the organization's policies (pins, role restrictions) that are
// not in this team.
[[nodiscard]] Result<Team> load_team(const std::string& path, const Organization& org,
                                     std::vector<Diagnostic>* warnings = nullptr);
[[nodiscard]] Result<Team> parse_team(std::string_view yaml_text, const std::string& file_name,
                                      const Organization& org, std::vector<Diagnostic>* warnings = nullptr);

// With `team`, agent names are checked against the team and the agents added by earlier
// steps; without it only their spelling is checked.
[[nodiscard]] Result<Scenario> load_scenario(const std::string& path, const Organization& org,
                                             const Team* team = nullptr);
[[nodiscard]] Result<Scenario> parse_scenario(std::string_view yaml_text, const std::string& file_name,
                                              const Organization& org, const Team* team = nullptr);

}  // namespace cadre::reorg::config
