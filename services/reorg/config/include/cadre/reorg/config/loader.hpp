// cadre::reorg::config: loads organization, team and scenario YAML files into typed structs.
//
//   std::vector<Diagnostic> warnings;
//   auto org = config::load_organization("config/organizations/ied.yaml", &warnings);
//   if (!org) { fmt::print(stderr, "{}\n", org.error().message); return 2; }
//   auto team = config::load_team("config/teams/lab.yaml", *org);
//   auto run = config::load_scenario("config/scenarios/lab-run.yaml", *org, &*team);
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

// validate(org)'s warnings go to `warnings` when given (errors fail the load).
[[nodiscard]] Result<Organization> load_organization(const std::string& path,
                                                     std::vector<Diagnostic>* warnings = nullptr);
[[nodiscard]] Result<Organization> parse_organization(std::string_view yaml_text,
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
