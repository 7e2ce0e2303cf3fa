// The Control Component (OBAA): Goal Reasoning (GoalTree), the Organization Model (agents,
// assignments), the Reorganization Algorithm (reorganize) and Organizational Reasoning, which
// decides when to reorganize and how (partial or full), stepped from outside.
//
//   ControlComponent cc{org};                        // org: a validated Organization
//   cc.add_agent(agent);                             // before or after start()
//   StepReport r = *cc.start();                      // initial trigger + first assignment
//   r = *cc.apply(Input{GoalAchieved{GoalId{4}}});   // every later change is one input
//   for (const Assignment& a : cc.assignments()) ...
//
//   // Or a batch: each input is checked and changes the goal tree and the agents at once, but
//   // the organization is reasoned about (and reorganized) once, at flush().
//   (void)cc.defer(in1); (void)cc.defer(in2);        // each may be rejected, like apply()
//   r = cc.flush();                                  // what apply() would report, for the batch
//
// Organizational reasoning (when to reorganize; tested in control_test.cpp):
//  - goals enter Active, an agent joins, is lost, decommissioned or readmitted, a policy
//    changes (pin, forbid), or goals are still unassigned: reorganize with the organization's
//    `on_change` mode (partial by default: only new and orphaned goals move);
//  - goals leave Active: their assignments are withdrawn;
//  - a possesses change: assignments whose potential became 0, or fell below
//    degrade_threshold x what it was when assigned, are orphaned and placed again; the others
//    keep their agent and role with their potential recomputed (StepReport::updated);
//  - an agent recovers (joins or comes back, is readmitted, a role is allowed to it again, a
//    capability improves) or the operator asks for a full reorganization, under the policy
//    least_workload: the reorganization (on_change's mode; the operator's: full) rebalances
//    the workload (ReorgProblem::rebalance), so that goals taken over by others while it was
//    away go back to it (within balance_tolerance of the holder's potential) instead of staying
//    with whoever took them (stability alone never moves them);
//  - a goal that no live agent can pursue is reported (behavioural policy `unassignable`,
//    e.g. escalate to the operator) and retried at every later reorganization.
//
// Bounded state: forget_final(ids) removes final goal instances that no later decision needs
// (GoalTree::forget's rules; a pinned instance stays, since unpinning it changes the policies).
//
// Determinism: the same inputs in the same order give the same trees, ids and assignments on
// every replica. Errors leave the state unchanged. Thread-safety: none; one owner steps it.
#pragma once

#include <map>
#include <memory>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/reorg/goal_tree.hpp"
#include "cadre/reorg/organization.hpp"
#include "cadre/reorg/reorganizer.hpp"

namespace cadre::reorg {

struct GoalAchieved { GoalId goal; };
struct GoalFailed { GoalId goal; };
struct AgentJoined { Agent agent; };            // a new agent, or a lost one coming back
struct AgentLost { AgentId agent; };            // liveliness lost, turned off
struct PossessesChanged { AgentId agent; CapabilityId capability; double value = 0.0; };
// Control by model manipulation (the operator's commands):
struct Decommission { AgentId agent; };         // take out of the organization until readmitted
struct Readmit { AgentId agent; };
struct PinGoal { GoalId goal; AgentId agent; };  // this goal instance only to this agent
struct UnpinGoal { GoalId goal; };
struct ForbidRole { RoleId role; AgentId agent; };
struct AllowRole { RoleId role; AgentId agent; };
struct Reorganize { ReorgMode mode = ReorgMode::kFull; };  // explicit request

using Input = std::variant<AppEvent, GoalAchieved, GoalFailed, AgentJoined, AgentLost, PossessesChanged,
                           Decommission, Readmit, PinGoal, UnpinGoal, ForbidRole, AllowRole, Reorganize>;

[[nodiscard]] std::string describe(const Input& in);

// What a behavioural policy asks the surrounding program to do.
struct Notice {
  std::string on;      // "unassignable", "agent_lost", "reorganized", or an event class
  std::string action;  // "escalate" or "log"
  std::string text;
};

// Whether a step re-optimized the assignment set, and how: kNone when the reorganizer did not
// run (the assignments are then the previous ones, with their potentials brought up to date).
enum class StepMode { kNone, kPartial, kFull };
[[nodiscard]] std::string_view to_string(StepMode m);

// What one step did. The potentials of `added`, `updated` and of assignments() are always the
// current ones (recomputed on every possesses, policy or agent change), and `oaf` is their sum,
// whether or not the step reorganized.
struct StepReport {
  ActiveChanges goals;                 // changes to the Active set
  bool reorganized = false;            // the reorganizer ran (mode != kNone)
  StepMode mode = StepMode::kNone;
  std::vector<Assignment> added;       // new assignments, or kept goals on another agent or role, in goal order
  std::vector<Assignment> withdrawn;   // assignments that ended, in goal order
  std::vector<Assignment> updated;     // kept as they were but with a new potential, in goal order
  std::vector<GoalId> unassignable;    // active leaves with no assignment now
  std::vector<Notice> notices;
  Score oaf = 0;
  // When the reorganizer ran and stopped at its work limit (one role per agent): how much more
  // oaf an optimal assignment set could have at most (ReorgResult::gap); 0 when proven optimal.
  Score gap = 0;
  // Goals the rebalancing moved from an agent carrying two or more goals more (counted in added).
  int rebalanced = 0;
  // True when the published assignment set differs from the previous one in any way.
  [[nodiscard]] bool assignments_changed() const {
    return !added.empty() || !withdrawn.empty() || !updated.empty();
  }
};

struct AgentRecord {
  Agent agent;
  bool live = true;
  bool decommissioned = false;
  [[nodiscard]] bool available() const { return live && !decommissioned; }
};

// Everything a ControlComponent knows beyond its organization file: what a journal stores and
// what a replica sends a peer that resynchronizes.
struct ControlState {
  std::vector<GoalInstance> goals;  // in id order
  GoalId next_goal_id;
  std::vector<AgentRecord> agents;  // in id order
  std::vector<Assignment> assignments;
  std::map<GoalId, Score> potential_when_assigned;
  std::map<GoalId, AgentId> goal_pins;
  std::vector<GoalPin> pins;                    // the policies as commands changed them
  std::vector<RoleRestriction> role_restrictions;
};

class ControlComponent {
 public:
  explicit ControlComponent(Organization org);
  ControlComponent(const ControlComponent&) = delete;
  ControlComponent& operator=(const ControlComponent&) = delete;
  ControlComponent(ControlComponent&&) noexcept;
  ControlComponent& operator=(ControlComponent&&) noexcept;
  ~ControlComponent();

  // Before start(): agents of the team. Fails on a duplicate id or unknown agent type.
  [[nodiscard]] Result<void> add_agent(Agent agent);
  [[nodiscard]] Result<StepReport> start();
  [[nodiscard]] Result<StepReport> apply(const Input& input);
  // Batches. defer() checks and applies one input to the goal tree and the agents (an error
  // leaves the state unchanged, as in apply()); flush() then reasons about the organization once
  // for everything deferred since the last flush, as apply() does for one input. Assignments
  // change only at flush(). A replica's log carries the batch boundaries (LogEntry::closes_batch)
  // so that backups flush where the primary did. state() must not be taken with inputs deferred.
  [[nodiscard]] Result<void> defer(const Input& input);
  [[nodiscard]] StepReport flush();
  [[nodiscard]] bool has_deferred() const { return deferred_ != nullptr; }
  // Removes each final goal instance in `ids` with its subtree from the goal tree, as far as
  // GoalTree::forget allows and except pinned instances (and so their ancestors); returns what
  // left, each id's part in id order. Live or unknown ids leave nothing. Not with inputs
  // deferred. A final instance has no assignment, so the assignments do not change.
  [[nodiscard]] std::vector<GoalInstance> forget_final(std::span<const GoalId> ids);

  [[nodiscard]] const Organization& organization() const { return *org_; }
  [[nodiscard]] const GoalTree& goals() const { return *tree_; }
  [[nodiscard]] const std::map<AgentId, AgentRecord>& agents() const { return agents_; }
  [[nodiscard]] const std::vector<Assignment>& assignments() const { return assignments_; }
  [[nodiscard]] std::vector<GoalId> unassignable() const;
  [[nodiscard]] Score oaf() const;
  [[nodiscard]] bool started() const { return tree_->started(); }

  [[nodiscard]] ControlState state() const;
  // Rebuilds a component from a state taken from one with the same organization file.
  [[nodiscard]] static Result<ControlComponent> restore(Organization org, ControlState state);

 private:
  struct Plan;  // what one input asks for
  [[nodiscard]] Result<Plan> plan(const Input& input);
  [[nodiscard]] Result<StepReport> run(Plan plan);
  [[nodiscard]] std::vector<Agent> available_agents() const;
  [[nodiscard]] std::vector<GoalToAssign> active_goals() const;  // from the tree, O(n)
  void sync_active(const ActiveChanges& changes);
  [[nodiscard]] bool is_active_leaf(GoalId id) const;
  void notify(StepReport& report, const std::string& on, const std::string& text) const;
  // Recomputes every assignment's potential; the changed ones go to report.updated.
  void refresh_potentials(StepReport& report);

  std::unique_ptr<Organization> org_;  // stable address: the tree refers to org_->goals
  std::unique_ptr<GoalTree> tree_;
  std::map<AgentId, AgentRecord> agents_;
  std::vector<Assignment> assignments_;                // in goal order
  std::vector<GoalToAssign> active_;                   // the tree's Active leaves, in id order
  std::map<GoalId, Score> potential_when_assigned_;    // for degrade_threshold
  std::map<GoalId, AgentId> goal_pins_;                // operator pins of single instances
  std::unique_ptr<Plan> deferred_;                     // what defer() collected since flush()
};

}  // namespace cadre::reorg
