// OMACS organization model (paper section 2.1): capabilities, roles, agent types, agents,
// policies; achieves, possesses, rcf, potential.
//
//   Organization org = ...;                       // usually from config::load_organization
//   Agent a{.id = AgentId{"p1"}, .types = {AgentTypeId{"Patroller"}}};
//   a.possesses = org.type_possesses(a.types);    // then per-agent overrides and live changes
//   Score p = org.potential(a, RoleId{"Patroller"}, GoalClassId{"PatrolArea"});
//
// rcf kinds (chosen per role): kMean (the paper's default: 0 if any required capability is 0,
// else the mean), kMinimum, kGeometricMean, kWeightedMean (weights per required capability;
// still 0 if any required capability is 0). A role that requires nothing has rcf 1.
// potential(a, r, g) = achieves(r, class(g)) * rcf(a, r), rounded to a Score.
// Assignment policies restrict who may play which role for which goal; see Policies.
// Thread-safety: immutable after loading.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cadre/reorg/goal_model.hpp"
#include "cadre/reorg/score.hpp"

namespace cadre::reorg {

struct Capability {
  CapabilityId id;
  std::string description;
  SourceLocation where;
};

enum class RcfKind { kMean, kMinimum, kGeometricMean, kWeightedMean };
[[nodiscard]] std::string_view to_string(RcfKind k);
[[nodiscard]] std::optional<RcfKind> rcf_kind_from_string(std::string_view s);

struct Role {
  RoleId id;
  std::vector<CapabilityId> requires_caps;
  std::map<CapabilityId, double> weights;     // kWeightedMean only; missing weight = 1
  std::map<GoalClassId, double> achieves;     // goal class -> [0, 1]; missing = 0
  RcfKind rcf = RcfKind::kMean;
  std::string description;
  SourceLocation where;
};

struct AgentType {
  AgentTypeId id;
  std::map<CapabilityId, double> possesses;   // missing = 0
  std::string description;
  SourceLocation where;
};

// A team member. `possesses` is the live value: starts from its types (the maximum over them),
// then the team file's overrides, then runtime changes (health, operator).
struct Agent {
  AgentId id;
  std::vector<AgentTypeId> types;
  std::map<CapabilityId, double> possesses;
  SourceLocation where;
};

// --- policies ---------------------------------------------------------------------------------

// "role R only for (or never for) these agents / agent types".
struct RoleRestriction {
  RoleId role;
  bool only = true;  // true: only these may play it; false: these may never play it
  std::vector<AgentId> agents;
  std::vector<AgentTypeId> types;
  SourceLocation where;
};

// "goals of class C (whose parameters match `match`) are pursued by agent A".
struct GoalPin {
  GoalClassId goal_class;
  Params match;  // empty: every instance of the class
  AgentId agent;
  SourceLocation where;
};

struct AssignmentPolicies {
  std::optional<int> max_goals_per_agent;  // k; empty: no limit
  bool one_role_per_agent = false;         // an agent plays at most one role at a time
  std::vector<RoleRestriction> role_restrictions;
  std::vector<GoalPin> pins;
};

enum class ReorgMode { kPartial, kFull };
[[nodiscard]] std::string_view to_string(ReorgMode m);

struct ReorganizationPolicies {
  // Among equally good assignments, new goals go to the least loaded agents (the paper's IED
  // policy). Off: any optimal assignment, chosen by the fixed order.
  bool least_workload = true;
  // A still-valid assignment is not moved without a gain in oaf.
  bool stability = true;
  // What cadre does when goals or agents change: kPartial places only new and orphaned goals.
  ReorgMode on_change = ReorgMode::kPartial;
  // Reorganize when a current assignment's potential falls below this fraction of what it was
  // when made (0 disables; a potential of 0 always reorganizes).
  double degrade_threshold = 0.0;
  // Rebalancing (reorganizer.hpp, ReorgProblem::rebalance) may move a goal to a less loaded
  // agent whose potential for it is at least (1 - balance_tolerance) x its holder's: equally
  // able robots differ by their sensors' health scores (a camera at 0.95 or 0.97), and an exact
  // tie would leave a recovered robot idle. In [0, 1]; 0: only at no loss of potential.
  double balance_tolerance = 0.1;
};

// Behavioural policy: when `on` happens, do `action` (e.g. unassignable -> escalate).
struct BehaviouralPolicy {
  std::string on;      // an event class id, or "unassignable", "agent_lost", "reorganized"
  std::string action;  // "escalate" (tell the operator), "log"
  SourceLocation where;
};

struct Policies {
  AssignmentPolicies assignment;
  ReorganizationPolicies reorganization;
  std::vector<BehaviouralPolicy> behavioural;
};

// One object per physical thing (objects.hpp, ObjectTable): which event reports an object found.
struct ObjectPolicy {
  EventClassId report;         // the event a robot raises on finding an object
  std::string id_param;        // its string parameter naming the object (replaced by the table's id)
  std::string position_param;  // its point parameter
  double gate_m = 3.0;         // a report this close to a known object (or closer) is that object
  // Its optional number parameter: the reporter's 1-sigma position uncertainty (m; 0 or absent:
  // not estimated). Consumed by the object table (objects.hpp), never passed to the goal model,
  // so the report event need not declare it and old senders, without it, work as before.
  std::string sigma_param = "position_sigma";
  SourceLocation where;
};

struct Organization {
  std::string name;
  GoalModel goals;
  std::vector<Capability> capabilities;
  std::vector<Role> roles;
  std::vector<AgentType> agent_types;
  Policies policies;
  std::optional<ObjectPolicy> objects;  // none: every report is a new object

  [[nodiscard]] const Role* find_role(const RoleId& id) const;
  [[nodiscard]] const AgentType* find_type(const AgentTypeId& id) const;
  [[nodiscard]] const Capability* find_capability(const CapabilityId& id) const;

  // possesses of an agent of these types: the maximum over the types.
  [[nodiscard]] std::map<CapabilityId, double> type_possesses(const std::vector<AgentTypeId>& types) const;
  [[nodiscard]] double achieves(const RoleId& role, const GoalClassId& goal) const;
  [[nodiscard]] double rcf(const Agent& agent, const Role& role) const;
  // achieves * rcf, rounded; 0 when a role restriction forbids the agent the role.
  [[nodiscard]] Score potential(const Agent& agent, const Role& role, const GoalClassId& goal) const;
  [[nodiscard]] bool may_play(const Agent& agent, const RoleId& role) const;
  // The roles that achieve `goal` with a positive achieves, in id order.
  [[nodiscard]] std::vector<const Role*> roles_for(const GoalClassId& goal) const;
};

// Checks the OMACS part (names resolve, values in [0,1], policies refer to real things) and
// warns for a leaf goal that no role achieves. Includes validate(goals).
[[nodiscard]] std::vector<Diagnostic> validate(const Organization& org);

}  // namespace cadre::reorg
