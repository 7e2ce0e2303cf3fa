// GMoDS runtime model: the goal instance tree and its six sets (paper section 2.2.2, Figure 4).
//
//   GoalTree tree{model};                     // model: a validated GoalModel, outlives the tree
//   ActiveChanges c = tree.initial_trigger();   // root and every non-triggered descendant
//   auto r = tree.occurred(AppEvent{EventClassId{"monitor"}, {{"area", poly}}, interact_goal});
//   auto s = tree.achieved(divide_goal);        // general events: achieved(g), failed(g)
//
// Only Figure 4's transitions happen: Triggered -> Active | Failed | Obviated | Removed and
// Active -> Achieved | Failed | Obviated | Removed. Achieved, Failed, Obviated, Removed are final.
//
// Semantics cadre chose where the paper is silent (tested in test/unit/goal_tree_test.cpp):
//  - Placement: a triggered instance of class `to` is attached under the nearest ancestor-or-self
//    of the pursued instance whose class is `to`'s parent class. A non-triggered child is created
//    with its parent and inherits its parameters by name.
//  - Duplicates: an event that would create an instance equal (class, parent, parameters) to one
//    that is Triggered or Active creates nothing; after the first is final, it creates a new one.
//  - AND parent: achieved when it has at least one child instance that is not Removed, and every
//    such child is Achieved or Obviated (at least one Achieved). So Monitor Area stays Active
//    while any Patrol Area under it is not achieved, and an AND parent whose children are all
//    still to be triggered is not achieved. OR parent: achieved when one child is Achieved; its
//    other Triggered/Active descendants become Obviated.
//  - Failure: an AND parent fails when one child fails; an OR parent when it has at least one
//    child that is not Removed and all such children have Failed. The rest of a failed parent's
//    Triggered/Active descendants become Obviated; so do those of an achieved parent.
//  - Precedence scope: precedes(b, a) holds an `a` instance while any `b` instance under the same
//    instance of the lowest common ancestor class of b and a is Triggered or Active. If such a
//    `b` instance fails, the waiting `a` instance fails too. Removed and Obviated `b` instances
//    do not count ("a removed goal is treated as if it never existed").
//  - Negative trigger: removes every Triggered or Active instance of `to` (anywhere in the tree)
//    whose parameters match the event's on the names they share, with its live descendants.
//
// Determinism: ids are issued in creation order; every list is in id order. Same model and same
// calls give the same tree, ids and changes. Complexity: occurred() is O(n) in live instances.
// Thread-safety: none; one owner steps it.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/reorg/goal_model.hpp"

namespace cadre::reorg {

enum class GoalState { kTriggered, kActive, kAchieved, kFailed, kObviated, kRemoved };
[[nodiscard]] std::string_view to_string(GoalState s);
[[nodiscard]] std::optional<GoalState> goal_state_from_string(std::string_view s);
[[nodiscard]] constexpr bool is_final(GoalState s) {
  return s != GoalState::kTriggered && s != GoalState::kActive;
}

struct GoalInstance {
  GoalId id;
  GoalClassId cls;
  Params params;
  std::optional<GoalId> parent;
  std::vector<GoalId> children;  // creation order
  GoalState state = GoalState::kTriggered;
};

// An application-specific event (an instance of an EventClass) raised while pursuing `pursued`.
struct AppEvent {
  EventClassId cls;
  Params params;
  GoalId pursued;
};

// Changes to the Active set (what OMACS sees as changes to the organization's goals).
struct ActiveChanges {
  std::vector<GoalId> added;    // became Active, in id order
  std::vector<GoalId> removed;  // left Active (achieved, failed, obviated or removed), in id order
  std::vector<GoalId> created;  // new instances (Triggered or straight to Active), in id order
  [[nodiscard]] bool empty() const { return added.empty() && removed.empty() && created.empty(); }
};

class GoalTree {
 public:
  explicit GoalTree(const GoalModel& model);

  // The initial event e0: adds the root and, recursively, every child not triggered by an event.
  // Fails (kConflict) when called twice.
  [[nodiscard]] Result<ActiveChanges> initial_trigger();
  // An application event. Errors (tree unchanged): unknown event class, unknown or non-Active
  // pursued goal, no trigger for (pursued class, event), missing or mistyped parameters.
  [[nodiscard]] Result<ActiveChanges> occurred(const AppEvent& event);
  // General events on an Active leaf (tree unchanged on error).
  [[nodiscard]] Result<ActiveChanges> achieved(GoalId goal);
  [[nodiscard]] Result<ActiveChanges> failed(GoalId goal);

  [[nodiscard]] const GoalInstance* find(GoalId id) const;
  [[nodiscard]] const std::map<GoalId, GoalInstance>& instances() const { return instances_; }
  [[nodiscard]] std::vector<GoalId> in_state(GoalState s) const;
  // Active leaf instances: what agents are assigned to.
  [[nodiscard]] std::vector<GoalId> active_leaves() const;
  [[nodiscard]] const GoalModel& model() const { return model_; }
  [[nodiscard]] bool started() const { return started_; }

  // Rebuilds a tree from a snapshot (a journal or a peer replica). Checks structural consistency.
  [[nodiscard]] static Result<GoalTree> restore(const GoalModel& model,
                                                std::vector<GoalInstance> instances, GoalId next_id);
  [[nodiscard]] GoalId next_id() const { return GoalId{next_id_}; }

 private:
  struct Pending;  // the changes being collected by one operation
  GoalId create(const GoalClassId& cls, Params params, std::optional<GoalId> parent, Pending& p);
  void expand_untriggered_children(GoalId parent, Pending& p);
  void set_state(GoalId id, GoalState s, Pending& p);
  void finish_subtree(GoalId id, GoalState s, Pending& p);  // live descendants -> s
  void settle(Pending& p);  // propagate achievement/failure and activate unblocked goals
  [[nodiscard]] bool blocked_by_precedence(const GoalInstance& g, bool* failed_dependency) const;
  [[nodiscard]] std::optional<GoalId> scope_instance(const GoalInstance& g, const GoalClassId& lca) const;
  [[nodiscard]] GoalClassId lowest_common_ancestor(const GoalClassId& a, const GoalClassId& b) const;
  [[nodiscard]] bool is_descendant(GoalId maybe_descendant, GoalId ancestor) const;
  ActiveChanges finish(Pending& p);

  const GoalModel& model_;
  std::map<GoalId, GoalInstance> instances_;
  std::uint64_t next_id_ = 1;
  bool started_ = false;
};

}  // namespace cadre::reorg
