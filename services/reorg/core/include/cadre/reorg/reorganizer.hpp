// The reorganization algorithm (OMACS RA): the optimal assignment set under the policies.
//
//   ReorgProblem p;
//   p.org = &org;  p.agents = live;  p.goals = active_leaves;  p.current = phi;
//   p.mode = ReorgMode::kPartial;
//   Result<ReorgResult> r = reorganize(p);
//   for (const Assignment& a : r->assignments) ...;   // r->unassignable: goals left without one
//
// Guarantee. Among all assignment sets that every assignment policy allows (each goal to at most
// one <agent, role> with potential > 0; at most k goals per agent; at most one role per agent if
// that policy is on; role restrictions; pins), the result is lexicographically best by:
//   1. the highest oaf (the sum of potentials, exact on Scores);
//   2. then (policy `stability`) the fewest moved assignments: current assignments that are still
//      valid (live agent, active goal, the pin allows it, potential > 0 for its role) but not
//      kept as they are (same agent, same role);
//   3. then (policy `least_workload`) the least workload: the sum over agents of load^2, where
//      load is an agent's number of assignments (kept ones included); so among equally able
//      agents loads differ by at most one and new goals go to the least loaded agents. Leaving a
//      goal unassigned at no loss of oaf is also "less work" and is preferred;
//   4. then a deterministic choice: the result is a function of the id-ordered input, so the
//      same inputs in any order give the same output. (It is not promised to be the smallest in
//      some order; replicas agree because they run the same code on the same input.)
// An agent uses its best role for a goal; between equally good roles it keeps the current one,
// else takes the smallest role id. A pin (the first in the list whose class matches and whose
// `match` parameters the goal has, with equal values) allows only its agent; pinned to a lost
// agent, the goal is unassignable.
// kPartial keeps every still-valid current assignment, except that if k or one-role would be
// broken (the policies changed), it keeps them in goal id order while they fit and places the
// rest again; it places new and orphaned goals under criteria 1 and 3. kFull reconsiders every
// goal. Every goal without an assignment in the result, for lack of a capable agent or of
// capacity, is listed in `unassignable`. `moved` and `workload` are always computed; the
// current assignments' `potential` fields are ignored (recomputed). Of several current
// assignments naming one goal, the first valid one in (goal, agent, role) order counts.
//
// Potentials: the default is Organization::potential. A custom PotentialFunction refines it: it
// is called only for roles whose achieves for the goal's class is positive, role restrictions
// still apply, and its result is clamped to [0, 1]. With `depends_on_params = false` it is
// evaluated once per (agent, role, class), on the class's lowest-id goal.
//
// Algorithm. Without `one_role_per_agent`: two min-cost flows (LEMON NetworkSimplex, int64
// costs). Interchangeable goals (same class and pin; every goal alone when the potential
// depends on parameters) form one node; agents are nodes with capacity k. Stage 1 maximizes
// oaf * (K+1) + kept, K the number of keepable goals, i.e. criteria 1 and 2 exactly. Stage 2
// minimizes sum(load^2) on the optimal face of stage 1 (arcs with non-zero reduced cost fixed,
// from stage 1's duals, checked by complementary slackness), with the convex cost as unit arcs
// up to a load level that doubles until it is provably not binding. Cost: the two simplex runs
// on O(groups x agents + goals) arcs plus O(G log G) canonicalization; 1,000 agents x 10,000
// goals in tens of ms, see services/reorg/README.md for the measured table.
// With `one_role_per_agent` (reorganizer_bnb.cpp): depth-first branch and bound over the
// agents' roles. A node fixes the roles of some agents; its bound is the flow above with the
// other agents free to use any role per goal (a relaxation: lexicographically at least as good
// as every completion on oaf, kept and workload). A relaxation that already gives every agent
// one role is the node's optimum. Branching: the first-undecided agent of the equivalence class
// (equal potentials for every role and class, equal fixed load and role, equal current goals
// per class and role, no pin) of an agent the relaxation gives two roles; equal agents take
// roles in non-decreasing order (symmetry broken), the undecided ones restricted in the bound to
// roles no smaller than the last decided one's, and a member is branched on as "takes the
// smallest role left" or "no undecided member takes it" (counts per role). Incumbents: dives that fix each split agent to its main role, from the relaxation
// and from the current assignment (warm start). The answer is the flow restricted to the
// best roles found, so it is exact for those roles and follows the tie rules above.
// The search is limited in work, never in time: `work_limit` flow solves (nodes), plus at most
// two per agent for the dives that give the first answer, so every replica computes the same one. When the limit is hit the best set found is returned
// with `gap` = the largest bound of an unexplored node minus its oaf (0: its oaf is proven
// optimal; the lower criteria are then not proven). Exponential in the worst case; measured on
// random organizations in test/bench/one_role_bench.cpp (services/reorg/README.md).
// `one_role_method = kGlpk` instead runs the former integer program (GLPK branch-and-cut over
// (agent, role, goal group) counts, the objective scalarized by integer weights; the flow then
// places the goals), for comparison: it fails with kTooLarge when the weighted objective would
// not be exact in doubles (>= 2^53), beyond 200,000 columns, or beyond `work_limit` GLPK
// branch-and-bound nodes (never a time limit either).
//
// Errors: kInvalidInput for a null organization or duplicate agent or goal ids; kInternal if a
// solver misbehaves. Pure; thread-safe for distinct problems (GLPK's environment is per thread).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/reorg/organization.hpp"

namespace cadre::reorg {

// An active leaf goal to be assigned.
// (Members have `{}` initializers so that g++ 12 does not warn about designated initializers
// that leave some out.)
struct GoalToAssign {
  GoalId id{};
  GoalClassId cls{};
  Params params{};
};

struct Assignment {
  AgentId agent{};
  RoleId role{};
  GoalId goal{};
  Score potential = 0;
  auto operator<=>(const Assignment&) const = default;
};

// A pluggable potential. The default is Organization::potential (depends on the goal's class
// only); a custom one may read the goal's parameters (e.g. distance to an area) and must then
// say so with `depends_on_params = true`. It must be deterministic; it is called from the
// calling thread only.
struct PotentialFunction {
  std::function<Score(const Organization&, const Agent&, const Role&, const GoalToAssign&)> fn{};
  bool depends_on_params = false;
};

// How one_role_per_agent is solved (see the header comment).
enum class OneRoleMethod { kBranchAndBound, kGlpk };

// The one-role search's default work limit: flow solves (nodes) for kBranchAndBound, GLPK
// branch-and-bound nodes for kGlpk.
inline constexpr std::int64_t kDefaultOneRoleWorkLimit = 20'000;

struct ReorgProblem {
  const Organization* org = nullptr;  // must outlive the call
  std::vector<Agent> agents{};        // the live agents
  std::vector<GoalToAssign> goals{};  // the Active leaf goals
  std::vector<Assignment> current{};  // the current assignment set (may name dead agents, gone goals)
  ReorgMode mode = ReorgMode::kFull;
  PotentialFunction potential{};      // empty fn: Organization::potential
  OneRoleMethod one_role_method = OneRoleMethod::kBranchAndBound;
  std::int64_t work_limit = kDefaultOneRoleWorkLimit;  // one_role_per_agent only; at least 1
  // kBranchAndBound: false leaves out the dives that give the first incumbent, so the search
  // alone must find the answer (tests check its branching and symmetry rules this way).
  bool one_role_dives = true;
  // Workload rebalancing (either mode): after the optimum above, goals move one at a time from
  // the most loaded agent to an agent carrying at least two fewer that every assignment policy
  // lets take the goal at a potential of at least (1 - balance_tolerance) x its holder's (the
  // organization's reorganization policy; 0: no loss of oaf), until no such move is left (each
  // move lowers sum(load^2) by at least 2, so it ends). The moved goal is the holder's
  // highest-id movable one, its new agent the least loaded able one (then the smallest id), in
  // the agent's current role if one_role_per_agent, else its best role. It trades stability
  // (criterion 2; in kPartial, keeping every valid assignment) and at most the tolerance of oaf
  // per moved goal for workload balance: the Control Component sets it when an agent recovered
  // (returned, readmitted, a capability improved) and on an operator's full reorganization, so
  // that a recovered agent gets work back from one that took over its goals. A local search, not
  // a lexicographic optimum across goal classes; it stops after 1e7 candidate checks (counted,
  // never timed: every replica stops at the same point). Recorded in ReorgResult::rebalanced;
  // check_policies does not expect kPartial's kept assignments kept when it is set.
  bool rebalance = false;
};

struct ReorgResult {
  std::vector<Assignment> assignments{};  // in goal id order
  std::vector<GoalId> unassignable{};     // in id order
  Score oaf = 0;
  int moved = 0;                          // criterion 2
  std::int64_t workload = 0;              // criterion 3: sum of load^2
  std::string solver{};                   // "flow", "bnb", "mip" (GLPK) or "exhaustive"
  // one_role_per_agent: proven bound on how much more oaf an optimum could have (0: optimal)
  // and the work done (flow solves for "bnb", GLPK nodes for "mip").
  Score gap = 0;
  std::int64_t work = 0;
  int rebalanced = 0;                     // goals ReorgProblem::rebalance moved (counted in moved)
};

[[nodiscard]] Result<ReorgResult> reorganize(const ReorgProblem& problem);

// Reference solver for tests: tries every assignment set (each goal unassigned or given to an
// agent in one of its best roles, or with one_role_per_agent in any role with potential > 0)
// and keeps the lexicographically best. Fails with kTooLarge when the product over goals of
// their numbers of choices exceeds 5e6.
[[nodiscard]] Result<ReorgResult> reorganize_exhaustive(const ReorgProblem& problem);

// Checks a result against every assignment policy and the problem; empty when all hold.
// Checks: goal order and uniqueness, goals in the problem, live agents, existing roles, each
// potential positive and equal to the recomputed one, role restrictions, pins, k, one role per
// agent, in kPartial every kept-by-rule current assignment kept, and that unassignable, oaf,
// moved and workload describe the assignments. Not a check of optimality.
[[nodiscard]] std::vector<std::string> check_policies(const ReorgProblem& problem,
                                                      const ReorgResult& result);

}  // namespace cadre::reorg
