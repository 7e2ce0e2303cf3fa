#include "cadre/reorg/goal_tree.hpp"

#include <algorithm>
#include <set>

namespace cadre::reorg {

std::string_view to_string(GoalState s) {
  switch (s) {
    case GoalState::kTriggered: return "triggered";
    case GoalState::kActive: return "active";
    case GoalState::kAchieved: return "achieved";
    case GoalState::kFailed: return "failed";
    case GoalState::kObviated: return "obviated";
    case GoalState::kRemoved: return "removed";
  }
  return "?";
}

std::optional<GoalState> goal_state_from_string(std::string_view s) {
  for (auto st : {GoalState::kTriggered, GoalState::kActive, GoalState::kAchieved, GoalState::kFailed,
                  GoalState::kObviated, GoalState::kRemoved}) {
    if (to_string(st) == s) return st;
  }
  return std::nullopt;
}

// What one operation changed: the state each touched goal had before it, and what it created.
struct GoalTree::Pending {
  std::map<GoalId, GoalState> before;  // absent: created by this operation
  std::vector<GoalId> created;
};

GoalTree::GoalTree(const GoalModel& model) : model_(model) {}

GoalId GoalTree::create(const GoalClassId& cls, Params params, std::optional<GoalId> parent, Pending& p) {
  const GoalId id{next_id_++};
  instances_.emplace(id, GoalInstance{id, cls, std::move(params), parent, {}, GoalState::kTriggered});
  if (parent) instances_.at(*parent).children.push_back(id);
  p.created.push_back(id);
  expand_untriggered_children(id, p);
  return id;
}

void GoalTree::expand_untriggered_children(GoalId parent, Pending& p) {
  const GoalClass* cls = model_.find_goal(instances_.at(parent).cls);
  CADRE_EXPECTS(cls != nullptr);
  for (const auto& child_id : cls->children) {
    if (model_.is_event_triggered(child_id)) continue;
    const GoalClass* child = model_.find_goal(child_id);
    CADRE_EXPECTS(child != nullptr);
    Params inherited;
    const Params& from = instances_.at(parent).params;
    for (const auto& spec : child->params) {
      auto it = from.find(spec.name);
      if (it != from.end()) inherited.emplace(spec.name, it->second);
    }
    create(child_id, std::move(inherited), parent, p);
  }
}

void GoalTree::set_state(GoalId id, GoalState s, Pending& p) {
  GoalInstance& g = instances_.at(id);
  if (g.state == s) return;
  CADRE_EXPECTS(!is_final(g.state));                                  // Figure 4: finals stay final
  CADRE_EXPECTS(!(g.state == GoalState::kTriggered && s == GoalState::kAchieved));  // only Active -> Achieved
  p.before.try_emplace(id, g.state);
  g.state = s;
}

void GoalTree::finish_subtree(GoalId id, GoalState s, Pending& p) {
  for (GoalId child : instances_.at(id).children) {
    if (!is_final(instances_.at(child).state)) set_state(child, s, p);
    finish_subtree(child, s, p);
  }
}

GoalClassId GoalTree::lowest_common_ancestor(const GoalClassId& a, const GoalClassId& b) const {
  for (const GoalClass* g = model_.find_goal(a); g != nullptr;
       g = g->parent ? model_.find_goal(*g->parent) : nullptr) {
    if (model_.is_ancestor_or_self(g->id, b)) return g->id;
  }
  return model_.root;
}

std::optional<GoalId> GoalTree::scope_instance(const GoalInstance& g, const GoalClassId& lca) const {
  const GoalInstance* cur = &g;
  while (cur != nullptr) {
    if (cur->cls == lca) return cur->id;
    cur = cur->parent ? find(*cur->parent) : nullptr;
  }
  return std::nullopt;
}

bool GoalTree::is_descendant(GoalId maybe_descendant, GoalId ancestor) const {
  const GoalInstance* cur = find(maybe_descendant);
  while (cur != nullptr && cur->parent) {
    if (*cur->parent == ancestor) return true;
    cur = find(*cur->parent);
  }
  return false;
}

bool GoalTree::blocked_by_precedence(const GoalInstance& g, bool* failed_dependency) const {
  bool blocked = false;
  for (const auto& prec : model_.precedences) {
    if (prec.after != g.cls) continue;
    const GoalClassId lca = lowest_common_ancestor(prec.before, prec.after);
    const std::optional<GoalId> scope = scope_instance(g, lca);
    if (!scope) continue;
    for (const auto& [id, other] : instances_) {
      if (other.cls != prec.before || !is_descendant(id, *scope)) continue;
      if (other.state == GoalState::kTriggered || other.state == GoalState::kActive) blocked = true;
      if (other.state == GoalState::kFailed) *failed_dependency = true;
    }
  }
  return blocked;
}

void GoalTree::settle(Pending& p) {
  bool changed = true;
  while (changed) {
    changed = false;
    for (auto& [id, g] : instances_) {
      if (is_final(g.state)) continue;
      // 1. A parent's fate follows its children.
      const GoalClass* cls = model_.find_goal(g.cls);
      if (g.state == GoalState::kActive && cls != nullptr && !cls->is_leaf()) {
        std::size_t live = 0, achieved = 0, failed = 0, obviated = 0;
        for (GoalId c : g.children) {
          switch (instances_.at(c).state) {
            case GoalState::kRemoved: continue;
            case GoalState::kAchieved: ++achieved; break;
            case GoalState::kFailed: ++failed; break;
            case GoalState::kObviated: ++obviated; break;
            default: break;
          }
          ++live;
        }
        std::optional<GoalState> outcome;
        if (cls->decomposition == Decomposition::kAnd) {
          if (failed > 0) outcome = GoalState::kFailed;
          else if (live > 0 && achieved > 0 && achieved + obviated == live) outcome = GoalState::kAchieved;
        } else {
          if (achieved > 0) outcome = GoalState::kAchieved;
          else if (live > 0 && failed == live) outcome = GoalState::kFailed;
        }
        if (outcome) {
          set_state(id, *outcome, p);
          finish_subtree(id, GoalState::kObviated, p);
          changed = true;
          continue;
        }
      }
      // 2. A triggered goal becomes Active once its parent is Active and nothing precedes it.
      if (g.state == GoalState::kTriggered) {
        const bool parent_active = !g.parent || instances_.at(*g.parent).state == GoalState::kActive;
        if (g.parent && is_final(instances_.at(*g.parent).state)) {
          // Its parent ended while it waited: it is no longer needed.
          set_state(id, GoalState::kObviated, p);
          finish_subtree(id, GoalState::kObviated, p);
          changed = true;
          continue;
        }
        bool failed_dependency = false;
        const bool blocked = blocked_by_precedence(g, &failed_dependency);
        if (failed_dependency) {
          set_state(id, GoalState::kFailed, p);
          finish_subtree(id, GoalState::kObviated, p);
          changed = true;
        } else if (parent_active && !blocked) {
          set_state(id, GoalState::kActive, p);
          changed = true;
        }
      }
    }
  }
}

ActiveChanges GoalTree::finish(Pending& p) {
  ActiveChanges out;
  out.created = p.created;
  std::set<GoalId> touched;
  for (const auto& [id, st] : p.before) touched.insert(id);
  touched.insert(p.created.begin(), p.created.end());
  for (GoalId id : touched) {
    auto it = p.before.find(id);
    const bool was_active = it != p.before.end() ? it->second == GoalState::kActive
                                                 : false;  // created in this operation
    const bool is_active = instances_.at(id).state == GoalState::kActive;
    if (!was_active && is_active) out.added.push_back(id);
    if (was_active && !is_active) out.removed.push_back(id);
  }
  return out;
}

Result<ActiveChanges> GoalTree::initial_trigger() {
  if (started_) return fail(ErrorCode::kConflict, "the initial trigger has already occurred");
  if (model_.find_goal(model_.root) == nullptr) {
    return fail(ErrorCode::kInvalidInput, "the root goal class '{}' is not declared", model_.root);
  }
  started_ = true;
  Pending p;
  create(model_.root, {}, std::nullopt, p);
  settle(p);
  return finish(p);
}

namespace {
Result<void> check_params(const std::vector<ParamSpec>& specs, const Params& given, std::string_view what) {
  for (const auto& spec : specs) {
    auto it = given.find(spec.name);
    if (it == given.end()) return fail(ErrorCode::kInvalidInput, "{} is missing parameter '{}'", what, spec.name);
    if (type_of(it->second) != spec.type) {
      return fail(ErrorCode::kInvalidInput, "{} parameter '{}' is {}, expected {}", what, spec.name,
                  to_string(type_of(it->second)), to_string(spec.type));
    }
  }
  for (const auto& entry : given) {
    const std::string& name = entry.first;  // not a structured binding: clang 14 cannot capture those
    const bool declared = std::any_of(specs.begin(), specs.end(), [&](const ParamSpec& s) { return s.name == name; });
    if (!declared) return fail(ErrorCode::kInvalidInput, "{} has no parameter '{}'", what, name);
  }
  return {};
}
}  // namespace

Result<ActiveChanges> GoalTree::occurred(const AppEvent& event) {
  if (!started_) return fail(ErrorCode::kConflict, "event '{}' before the initial trigger", event.cls);
  const EventClass* ev = model_.find_event(event.cls);
  if (ev == nullptr) return fail(ErrorCode::kNotFound, "unknown event class '{}'", event.cls);
  const GoalInstance* pursued = find(event.pursued);
  if (pursued == nullptr) return fail(ErrorCode::kNotFound, "event '{}' names unknown goal {}", event.cls, event.pursued);
  if (pursued->state != GoalState::kActive) {
    return fail(ErrorCode::kConflict, "event '{}' while pursuing goal {} ({}), which is {}, not active", event.cls,
                event.pursued, pursued->cls, to_string(pursued->state));
  }
  std::vector<const Trigger*> fired;
  for (const auto& t : model_.triggers) {
    if (t.event == event.cls && t.from == pursued->cls) fired.push_back(&t);
  }
  if (fired.empty()) {
    return fail(ErrorCode::kInvalidInput, "no trigger for event '{}' while pursuing a '{}' goal", event.cls,
                pursued->cls);
  }
  if (auto ok = check_params(ev->params, event.params, fmt::format("event '{}'", event.cls)); !ok) {
    return std::unexpected(ok.error());
  }

  // All checks passed: from here on the operation cannot fail.
  Pending p;
  const GoalInstance source = *pursued;  // `pursued` may dangle once instances are added
  for (const Trigger* t : fired) {
    const GoalClass* to = model_.find_goal(t->to);
    CADRE_EXPECTS(to != nullptr);
    if (t->negative) {
      for (auto& [id, g] : instances_) {
        if (g.cls == t->to && !is_final(g.state) && matches_common(event.params, g.params)) {
          set_state(id, GoalState::kRemoved, p);
          finish_subtree(id, GoalState::kRemoved, p);
        }
      }
      continue;
    }
    // Attach under the nearest ancestor-or-self of the pursued goal of the parent class.
    std::optional<GoalId> parent;
    for (const GoalInstance* cur = &instances_.at(source.id); cur != nullptr;
         cur = cur->parent ? &instances_.at(*cur->parent) : nullptr) {
      if (to->parent && cur->cls == *to->parent) {
        parent = cur->id;
        break;
      }
    }
    CADRE_EXPECTS(parent.has_value());  // validate() guarantees the parent class is an ancestor
    Params params;
    for (const auto& spec : to->params) params.emplace(spec.name, event.params.at(spec.name));
    const auto& siblings = instances_.at(*parent).children;
    const bool duplicate = std::any_of(siblings.begin(), siblings.end(), [&](GoalId s) {
      const GoalInstance& g = instances_.at(s);
      return g.cls == t->to && !is_final(g.state) && g.params == params;
    });
    if (!duplicate) create(t->to, std::move(params), parent, p);
  }
  settle(p);
  return finish(p);
}

Result<ActiveChanges> GoalTree::achieved(GoalId goal) {
  const GoalInstance* g = find(goal);
  if (g == nullptr) return fail(ErrorCode::kNotFound, "achieved: unknown goal {}", goal);
  const GoalClass* cls = model_.find_goal(g->cls);
  if (cls == nullptr || !cls->is_leaf()) {
    return fail(ErrorCode::kInvalidInput, "achieved: goal {} ({}) is not a leaf; parents follow their children",
                goal, g->cls);
  }
  if (g->state != GoalState::kActive) {
    return fail(ErrorCode::kConflict, "achieved: goal {} ({}) is {}, not active", goal, g->cls, to_string(g->state));
  }
  Pending p;
  set_state(goal, GoalState::kAchieved, p);
  settle(p);
  return finish(p);
}

Result<ActiveChanges> GoalTree::failed(GoalId goal) {
  const GoalInstance* g = find(goal);
  if (g == nullptr) return fail(ErrorCode::kNotFound, "failed: unknown goal {}", goal);
  const GoalClass* cls = model_.find_goal(g->cls);
  if (cls == nullptr || !cls->is_leaf()) {
    return fail(ErrorCode::kInvalidInput, "failed: goal {} ({}) is not a leaf; parents follow their children",
                goal, g->cls);
  }
  if (is_final(g->state)) {
    return fail(ErrorCode::kConflict, "failed: goal {} ({}) is already {}", goal, g->cls, to_string(g->state));
  }
  Pending p;
  set_state(goal, GoalState::kFailed, p);
  settle(p);
  return finish(p);
}

const GoalInstance* GoalTree::find(GoalId id) const {
  auto it = instances_.find(id);
  return it == instances_.end() ? nullptr : &it->second;
}

std::vector<GoalId> GoalTree::in_state(GoalState s) const {
  std::vector<GoalId> out;
  for (const auto& [id, g] : instances_) {
    if (g.state == s) out.push_back(id);
  }
  return out;
}

std::vector<GoalId> GoalTree::active_leaves() const {
  std::vector<GoalId> out;
  for (const auto& [id, g] : instances_) {
    if (g.state != GoalState::kActive) continue;
    const GoalClass* cls = model_.find_goal(g.cls);
    if (cls != nullptr && cls->is_leaf()) out.push_back(id);
  }
  return out;
}

Result<GoalTree> GoalTree::restore(const GoalModel& model, std::vector<GoalInstance> instances, GoalId next_id) {
  GoalTree tree{model};
  tree.started_ = !instances.empty();
  tree.next_id_ = next_id.value;
  for (auto& g : instances) {
    if (g.id.value == 0 || g.id.value >= next_id.value) {
      return fail(ErrorCode::kInvalidInput, "restore: goal id {} is outside [1, {})", g.id, next_id);
    }
    if (model.find_goal(g.cls) == nullptr) {
      return fail(ErrorCode::kInvalidInput, "restore: goal {} has unknown class '{}'", g.id, g.cls);
    }
    const GoalId id = g.id;
    if (!tree.instances_.emplace(id, std::move(g)).second) {
      return fail(ErrorCode::kInvalidInput, "restore: goal id {} appears twice", id);
    }
  }
  for (const auto& [id, g] : tree.instances_) {
    if (!g.parent) {
      if (g.cls != model.root) return fail(ErrorCode::kInvalidInput, "restore: goal {} has no parent", id);
      continue;
    }
    const GoalInstance* parent = tree.find(*g.parent);
    if (parent == nullptr) return fail(ErrorCode::kInvalidInput, "restore: goal {} has unknown parent {}", id, *g.parent);
    if (std::find(parent->children.begin(), parent->children.end(), id) == parent->children.end()) {
      return fail(ErrorCode::kInvalidInput, "restore: goal {} is not among its parent's children", id);
    }
  }
  return tree;
}

}  // namespace cadre::reorg
