// The reorganization algorithm (OMACS RA): the optimal assignment set under the policies.
//
//   ReorgProblem p{.org = &org, .agents = live, .goals = active_leaves, .current = phi,
//                  .mode = ReorgMode::kPartial};
//   Result<ReorgResult> r = reorganize(p);
//   for (const Assignment& a : r->assignments) ...;   // r->unassignable: goals nobody can pursue
//
// Guarantee. Among all assignment sets that every assignment policy allows (each goal to at most
// one <agent, role> with potential > 0; at most k goals per agent; at most one role per agent if
// that policy is on; role restrictions; pins), the result is lexicographically best by:
//   1. the highest oaf (the sum of potentials, exact on Scores);
//   2. then (policy `stability`) the fewest moved assignments: current assignments that are still
//      valid (live agent, active goal, allowed, potential > 0) but not kept as they are;
//   3. then (policy `least_workload`) the least workload: the sum over agents of load^2, where
//      load is an agent's number of assignments; so among equally able agents loads differ by at
//      most one and new goals go to the least loaded agents;
//   4. then a fixed order (agents and goals by id), so the output does not depend on the order
//      of the input vectors.
// kPartial keeps every still-valid current assignment and places only new and orphaned goals;
// kFull reconsiders every goal. A goal that no live agent can pursue is listed in
// `unassignable`, never dropped silently.
//
// Algorithm. Without `one_role_per_agent`, a min-cost flow (LEMON NetworkSimplex): goals that are
// interchangeable (same class, same pin, and with the default potential, same potentials) are
// one node; agents are nodes with capacity k; a kept assignment earns a bonus smaller than one
// Score unit of oaf; then the workload is balanced exactly inside the optimal face of that flow.
// O(flow on (classes x agents) arcs); 1,000 agents x 10,000 goals: see services/reorg/README.md.
// With `one_role_per_agent`, an integer program (GLPK, exact MIP) with the same objective.
// A potential that depends on a goal's parameters makes every goal its own node.
//
// Determinism: the inputs are put in canonical order first; the same inputs in any order give
// the same output. Pure; thread-safe for distinct problems.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/reorg/organization.hpp"

namespace cadre::reorg {

// An active leaf goal to be assigned.
struct GoalToAssign {
  GoalId id;
  GoalClassId cls;
  Params params;
};

struct Assignment {
  AgentId agent;
  RoleId role;
  GoalId goal;
  Score potential = 0;
  auto operator<=>(const Assignment&) const = default;
};

// A pluggable potential. The default is Organization::potential (depends on the goal's class
// only); a custom one may read the goal's parameters (e.g. distance to an area) and must then
// say so with `depends_on_params = true`.
struct PotentialFunction {
  std::function<Score(const Organization&, const Agent&, const Role&, const GoalToAssign&)> fn;
  bool depends_on_params = false;
};

struct ReorgProblem {
  const Organization* org = nullptr;
  std::vector<Agent> agents;        // the live agents
  std::vector<GoalToAssign> goals;  // the Active leaf goals
  std::vector<Assignment> current;  // the current assignment set (may name dead agents, gone goals)
  ReorgMode mode = ReorgMode::kFull;
  PotentialFunction potential;      // empty fn: Organization::potential
};

struct ReorgResult {
  std::vector<Assignment> assignments;  // in goal id order
  std::vector<GoalId> unassignable;     // in id order
  Score oaf = 0;
  int moved = 0;                        // criterion 2
  std::int64_t workload = 0;            // criterion 3: sum of load^2
  std::string solver;                   // "flow", "mip" or "exhaustive"
};

[[nodiscard]] Result<ReorgResult> reorganize(const ReorgProblem& problem);

// Reference solver for tests: tries every assignment set. Fails with kTooLarge beyond
// (agents+1)^goals > 5e6 combinations.
[[nodiscard]] Result<ReorgResult> reorganize_exhaustive(const ReorgProblem& problem);

// Checks a result against every assignment policy and the problem; empty when all hold.
[[nodiscard]] std::vector<std::string> check_policies(const ReorgProblem& problem,
                                                      const ReorgResult& result);

}  // namespace cadre::reorg
