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
// calls give the same tree, ids and changes.
//
// Settling: after each operation, until a pass changes nothing, every instance is looked at in
// id order (a pass): (1) an Active parent follows its children; (2) a Triggered instance is
// obviated when its parent is final, fails when a `before` instance in its precedence scope
// failed, and becomes Active when its parent is Active (or it is the root) and no `before`
// instance in its scope is Triggered or Active. The result is exactly that of these whole-tree
// passes, but it is computed with a worklist: only the instances whose inputs changed are looked
// at, in the same passes and the same order (an instance whose inputs did not change would not
// change either). A change wakes the instance itself, its parent, its Triggered children and
// the Triggered instances that a precedence holds in the same scope.
//
// Complexity, for n instances, tree depth d, T triggers, P precedences and C goal classes, the
// log n of the ordered indexes left out: an operation costs O(T + C) plus O(d * P + C) for each
// instance it creates, changes or wakes, plus the children of each instance that changes state
// and the descendants of each instance that ends (they are obviated or removed), plus, for a
// negative trigger, the live instances of its class. Nothing scans the tree: the duplicate check
// is a hash lookup, a parent's rule reads counts of its children's states, precedence reads a
// count per (precedence, scope instance); so an event that adds a PatrolArea beside N others
// costs O(log N). in_state() and active_leaves() are O(size of the result). restore() is
// O(n * (log n + d * P)); the first operation after it looks at every live instance once (a
// snapshot need not be settled, and the whole-tree passes would settle it). forget(g) costs
// O(s * (log n + d * P) + the siblings of g) for the s instances of g's subtree.
//
// Forgetting final instances (forget(); a bounded live state, see ReplicatedState). A final
// instance never changes again; what still reads one is (1) its parent's rule while the parent
// is live, which uses the counts of its children in each state; (2) precedence, which fails a
// waiting `after` instance once a `before` instance in its scope Failed; (3) the parent links
// (restore() wants every parent present). Both rules read final instances only as "is there at
// least one": an AND parent fails on one Failed child and is achieved when no child is
// Triggered or Active and one is Achieved; an OR parent is achieved on one Achieved child and
// fails when no child is Triggered, Active or Obviated and one Failed; Removed children count
// for nothing; precedence fails on one Failed `before`. So a final instance g can leave the tree
// without changing any later decision (the same states, ids, changes and assignments; errors
// name it as forgotten instead of by its state) when
//   (a) no child of g is left (children go first), and
//   (b) g's parent is final (it never reads its children again), or g is Removed, or another
//       child of g's parent is in g's state (the "at least one" stays true), and
//   (c) g is not Failed, or its class is `before` in no precedence whose scope instance above g
//       is live, or each such scope instance still counts another Failed `before` instance.
// A live parent therefore keeps one final child per state (at most two in practice: Obviated
// instances always have a final parent), and a live precedence scope one Failed
// `before` instance. Ids are never reused (next_id() only grows), so forgotten(id) tells an id
// whose instance left from one never issued: achieved/failed/occurred on it fail with
// kConflict, as on a final instance. Tested against an unpruned tree on random organizations
// (test/unit/replicated_test.cpp).
// Thread-safety: none; one owner steps it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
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
  // Every instance created or whose state changed (to any state), in id order: a superset of
  // the three lists above.
  std::vector<GoalId> changed;
  [[nodiscard]] bool empty() const {
    return added.empty() && removed.empty() && created.empty() && changed.empty();
  }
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

  // Rebuilds a tree from a snapshot (a journal or a peer replica). Checks structural consistency:
  // ids in [1, next_id) and unique, known classes, parents known, every parent's children list
  // names exactly the instances whose parent it is (once each), and no cycle. Started when it
  // has instances or next_id > 1 (every instance may have been forgotten).
  [[nodiscard]] static Result<GoalTree> restore(const GoalModel& model,
                                                std::vector<GoalInstance> instances, GoalId next_id);
  [[nodiscard]] GoalId next_id() const { return GoalId{next_id_}; }

  // Whether the final instance `id` can leave the tree now (rules (a) to (c) above).
  [[nodiscard]] bool forgettable(GoalId id) const;
  // Removes the final instance `id` and its subtree (all final), children first, except the
  // instances that are not forgettable, those for which keep(id) is true, and so their
  // ancestors. Returns what left, in id order; nothing when `id` is unknown or live.
  std::vector<GoalInstance> forget(GoalId id, const std::function<bool(GoalId)>& keep = {});
  // The id was issued and its instance has left the tree.
  [[nodiscard]] bool forgotten(GoalId id) const {
    return id.value >= 1 && id.value < next_id_ && !instances_.contains(id);
  }

 private:
  struct Pending;  // the changes being collected by one operation
  GoalId create(const GoalClassId& cls, Params params, std::optional<GoalId> parent, Pending& p);
  void expand_untriggered_children(GoalId parent, Pending& p);
  void set_state(GoalId id, GoalState s, Pending& p);
  void finish_subtree(GoalId id, GoalState s, Pending& p);  // live descendants -> s
  void settle(Pending& p);  // propagate achievement/failure and activate unblocked goals
  void evaluate(GoalId id, Pending& p);  // rules 1 and 2 of one settle pass on one instance
  void wake_dependents(const GoalInstance& g, Pending& p);  // g was created or changed state
  void index(const GoalInstance& g, bool add);  // adds g (in its current state) to the indexes or removes it
  [[nodiscard]] bool blocked_by_precedence(const GoalInstance& g, bool* failed_dependency) const;
  [[nodiscard]] bool is_duplicate(GoalId parent, const GoalClassId& cls, const Params& params) const;
  [[nodiscard]] std::optional<GoalId> scope_instance(const GoalInstance& g, const GoalClassId& lca) const;
  [[nodiscard]] GoalClassId lowest_common_ancestor(const GoalClassId& a, const GoalClassId& b) const;
  ActiveChanges finish(Pending& p);
  void forget_subtree(GoalId id, const std::function<bool(GoalId)>& keep, std::vector<GoalInstance>& out);

  const GoalModel& model_;
  std::map<GoalId, GoalInstance> instances_;
  std::uint64_t next_id_ = 1;
  bool started_ = false;
  bool unsettled_ = false;  // restored: the next settle() starts from every live instance

  // Indexes over instances_ (ids and counts only, so a copy of the tree stays valid). Kept by
  // index(), called from create() and set_state(); rebuilt by restore().
  std::array<std::set<GoalId>, 6> by_state_;  // indexed by GoalState
  std::set<GoalId> active_leaves_;
  std::map<GoalClassId, std::set<GoalId>> live_by_class_;  // Triggered or Active
  // Triggered or Active instances that have a parent, by a hash of (parent, class, params).
  std::unordered_multimap<std::size_t, GoalId> live_by_key_;
  // For each instance with children: how many children it has in each GoalState.
  std::unordered_map<std::uint64_t, std::array<std::size_t, 6>> child_states_;
  // For precedence i (model_.precedences[i]) and an instance s of its lowest common ancestor
  // class: the `before` instances strictly under s that are live (Triggered or Active) or
  // Failed, and the Triggered `after` instances whose scope is s.
  struct PrecedenceScope {
    std::size_t live = 0;
    std::size_t failed = 0;
    std::set<GoalId> waiting;
  };
  std::vector<GoalClassId> precedence_lca_;  // per precedence
  std::map<std::pair<std::size_t, GoalId>, PrecedenceScope> precedence_scopes_;
};

}  // namespace cadre::reorg
