#include "cadre/reorg/goal_tree.hpp"

#include <algorithm>
#include <functional>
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

namespace {

constexpr std::size_t slot(GoalState s) { return static_cast<std::size_t>(s); }

void hash_combine(std::size_t& seed, std::size_t h) {
  seed ^= h + 0x9e3779b97f4a7c15ULL + (seed << 6) + (seed >> 2);
}

// Equal doubles hash equal (0.0 and -0.0 included); a NaN is never equal, so its hash is free.
std::size_t hash_real(double d) { return std::hash<double>{}(d == 0.0 ? 0.0 : d); }

std::size_t hash_value(const Value& v) {
  struct Visitor {
    std::size_t operator()(bool b) const { return std::hash<bool>{}(b); }
    std::size_t operator()(std::int64_t i) const { return std::hash<std::int64_t>{}(i); }
    std::size_t operator()(double d) const { return hash_real(d); }
    std::size_t operator()(const std::string& str) const { return std::hash<std::string>{}(str); }
    std::size_t operator()(const Point& pt) const {
      std::size_t h = hash_real(pt.x);
      hash_combine(h, hash_real(pt.y));
      return h;
    }
    std::size_t operator()(const Polygon& poly) const {
      std::size_t h = poly.size();
      for (const Point& pt : poly) hash_combine(h, (*this)(pt));
      return h;
    }
  };
  std::size_t h = v.index();
  hash_combine(h, std::visit(Visitor{}, v));
  return h;
}

// The key of the duplicate check: instances equal in (parent, class, parameters) hash equal.
std::size_t duplicate_key(GoalId parent, const GoalClassId& cls, const Params& params) {
  std::size_t h = std::hash<std::uint64_t>{}(parent.value);
  hash_combine(h, std::hash<GoalClassId>{}(cls));
  for (const auto& [name, value] : params) {
    hash_combine(h, std::hash<std::string>{}(name));
    hash_combine(h, hash_value(value));
  }
  return h;
}

}  // namespace

// What one operation changed: the state each touched goal had before it, and what it created;
// and settle()'s worklist. Every change wakes the instances whose rules read it (see
// wake_dependents): an instance after the one being evaluated joins the current pass, one at or
// before it the next pass, exactly when the whole-tree passes would look at it again.
struct GoalTree::Pending {
  std::map<GoalId, GoalState> before;  // absent: created by this operation
  std::vector<GoalId> created;
  std::set<GoalId> current;           // still to evaluate in this pass, in id order
  std::set<GoalId> next;              // to evaluate in the next pass
  std::optional<GoalId> evaluating;   // empty outside settle()

  void wake(GoalId id) {
    if (evaluating && id <= *evaluating) {
      next.insert(id);
    } else {
      current.insert(id);
    }
  }
};

GoalTree::GoalTree(const GoalModel& model) : model_(model) {
  precedence_lca_.reserve(model_.precedences.size());
  for (const auto& prec : model_.precedences) {
    precedence_lca_.push_back(lowest_common_ancestor(prec.before, prec.after));
  }
}

GoalId GoalTree::create(const GoalClassId& cls, Params params, std::optional<GoalId> parent, Pending& p) {
  const GoalId id{next_id_++};
  auto [it, inserted] =
      instances_.emplace(id, GoalInstance{id, cls, std::move(params), parent, {}, GoalState::kTriggered});
  CADRE_EXPECTS(inserted);
  if (parent) instances_.at(*parent).children.push_back(id);
  index(it->second, true);
  p.created.push_back(id);
  wake_dependents(it->second, p);
  expand_untriggered_children(id, p);
  return id;
}

void GoalTree::index(const GoalInstance& g, bool add) {
  auto in = [add](std::set<GoalId>& set, GoalId id) {
    if (add) {
      set.insert(id);
    } else {
      set.erase(id);
    }
  };
  in(by_state_[slot(g.state)], g.id);
  const GoalClass* cls = model_.find_goal(g.cls);
  if (g.state == GoalState::kActive && cls != nullptr && cls->is_leaf()) in(active_leaves_, g.id);
  if (!is_final(g.state)) {
    in(live_by_class_[g.cls], g.id);
    if (g.parent) {
      const std::size_t key = duplicate_key(*g.parent, g.cls, g.params);
      if (add) {
        live_by_key_.emplace(key, g.id);
      } else {
        auto [first, last] = live_by_key_.equal_range(key);
        for (auto it = first; it != last; ++it) {
          if (it->second == g.id) {
            live_by_key_.erase(it);
            break;
          }
        }
      }
    }
  }
  if (g.parent) {
    std::size_t& n = child_states_[g.parent->value][slot(g.state)];
    n = add ? n + 1 : n - 1;
  }
  for (std::size_t i = 0; i < model_.precedences.size(); ++i) {
    const Precedence& prec = model_.precedences[i];
    const GoalClassId& lca = precedence_lca_[i];
    const bool live = !is_final(g.state);
    if (prec.before == g.cls && (live || g.state == GoalState::kFailed)) {
      // Counted in every instance of the scope class strictly above it.
      for (const GoalInstance* cur = g.parent ? find(*g.parent) : nullptr; cur != nullptr;
           cur = cur->parent ? find(*cur->parent) : nullptr) {
        if (cur->cls != lca) continue;
        auto it = precedence_scopes_.try_emplace({i, cur->id}).first;
        std::size_t& n = live ? it->second.live : it->second.failed;
        n = add ? n + 1 : n - 1;
        if (it->second.live == 0 && it->second.failed == 0 && it->second.waiting.empty()) {
          precedence_scopes_.erase(it);
        }
      }
    }
    if (prec.after == g.cls && g.state == GoalState::kTriggered) {
      if (const std::optional<GoalId> scope = scope_instance(g, lca)) {
        auto it = precedence_scopes_.try_emplace({i, *scope}).first;
        in(it->second.waiting, g.id);
        if (it->second.live == 0 && it->second.failed == 0 && it->second.waiting.empty()) {
          precedence_scopes_.erase(it);
        }
      }
    }
  }
}

void GoalTree::wake_dependents(const GoalInstance& g, Pending& p) {
  // Rules 1 and 2 of g itself read its state.
  if (!is_final(g.state)) p.wake(g.id);
  // Rule 1 of its parent reads the states of its children.
  if (g.parent) {
    if (const GoalInstance* parent = find(*g.parent); parent != nullptr && !is_final(parent->state)) {
      p.wake(parent->id);
    }
  }
  // Rule 2 of its Triggered children reads its state (only Triggered instances apply rule 2, and
  // an instance never returns to Triggered).
  for (GoalId c : g.children) {
    if (instances_.at(c).state == GoalState::kTriggered) p.wake(c);
  }
  // Rule 2 of the Triggered `after` instances whose precedence scope holds g reads its state.
  for (std::size_t i = 0; i < model_.precedences.size(); ++i) {
    if (model_.precedences[i].before != g.cls) continue;
    for (const GoalInstance* cur = g.parent ? find(*g.parent) : nullptr; cur != nullptr;
         cur = cur->parent ? find(*cur->parent) : nullptr) {
      if (cur->cls != precedence_lca_[i]) continue;
      auto it = precedence_scopes_.find({i, cur->id});
      if (it == precedence_scopes_.end()) continue;
      for (GoalId w : it->second.waiting) p.wake(w);
    }
  }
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
  index(g, false);
  g.state = s;
  index(g, true);
  wake_dependents(g, p);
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

// The original definition: `g` is blocked while some `before` instance strictly under g's
// scope instance is Triggered or Active, and fails when one of them Failed. The counts are kept
// by index().
bool GoalTree::blocked_by_precedence(const GoalInstance& g, bool* failed_dependency) const {
  bool blocked = false;
  for (std::size_t i = 0; i < model_.precedences.size(); ++i) {
    if (model_.precedences[i].after != g.cls) continue;
    const std::optional<GoalId> scope = scope_instance(g, precedence_lca_[i]);
    if (!scope) continue;
    auto it = precedence_scopes_.find({i, *scope});
    if (it == precedence_scopes_.end()) continue;
    if (it->second.live > 0) blocked = true;
    if (it->second.failed > 0) *failed_dependency = true;
  }
  return blocked;
}

bool GoalTree::is_duplicate(GoalId parent, const GoalClassId& cls, const Params& params) const {
  auto [first, last] = live_by_key_.equal_range(duplicate_key(parent, cls, params));
  return std::any_of(first, last, [&](const auto& entry) {
    const GoalInstance& g = instances_.at(entry.second);
    return g.parent == parent && g.cls == cls && !is_final(g.state) && g.params == params;
  });
}

void GoalTree::evaluate(GoalId id, Pending& p) {
  GoalInstance& g = instances_.at(id);
  if (is_final(g.state)) return;
  // 1. A parent's fate follows its children.
  const GoalClass* cls = model_.find_goal(g.cls);
  if (g.state == GoalState::kActive && cls != nullptr && !cls->is_leaf()) {
    std::array<std::size_t, 6> n{};
    if (auto it = child_states_.find(id.value); it != child_states_.end()) n = it->second;
    const std::size_t achieved = n[slot(GoalState::kAchieved)];
    const std::size_t failed = n[slot(GoalState::kFailed)];
    const std::size_t obviated = n[slot(GoalState::kObviated)];
    const std::size_t live =
        n[slot(GoalState::kTriggered)] + n[slot(GoalState::kActive)] + achieved + failed + obviated;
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
      return;
    }
  }
  // 2. A triggered goal becomes Active once its parent is Active and nothing precedes it.
  if (g.state == GoalState::kTriggered) {
    const bool parent_active = !g.parent || instances_.at(*g.parent).state == GoalState::kActive;
    if (g.parent && is_final(instances_.at(*g.parent).state)) {
      // Its parent ended while it waited: it is no longer needed.
      set_state(id, GoalState::kObviated, p);
      finish_subtree(id, GoalState::kObviated, p);
      return;
    }
    bool failed_dependency = false;
    const bool blocked = blocked_by_precedence(g, &failed_dependency);
    if (failed_dependency) {
      set_state(id, GoalState::kFailed, p);
      finish_subtree(id, GoalState::kObviated, p);
    } else if (parent_active && !blocked) {
      set_state(id, GoalState::kActive, p);
    }
  }
}

// The whole-tree passes (repeat { evaluate every instance in id order } until nothing changes),
// restricted to the instances whose inputs changed since they were last evaluated. An instance
// whose inputs did not change would evaluate to no change, so the result is the same.
void GoalTree::settle(Pending& p) {
  if (unsettled_) {
    unsettled_ = false;
    for (const auto& [id, g] : instances_) {
      if (!is_final(g.state)) p.current.insert(id);
    }
  }
  for (;;) {
    if (p.current.empty()) {
      if (p.next.empty()) break;
      std::swap(p.current, p.next);
    }
    const GoalId id = *p.current.begin();
    p.current.erase(p.current.begin());
    p.evaluating = id;
    evaluate(id, p);
  }
  p.evaluating.reset();
}

ActiveChanges GoalTree::finish(Pending& p) {
  ActiveChanges out;
  out.created = p.created;
  std::set<GoalId> touched;
  for (const auto& [id, st] : p.before) touched.insert(id);
  touched.insert(p.created.begin(), p.created.end());
  out.changed.assign(touched.begin(), touched.end());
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
  if (pursued == nullptr && forgotten(event.pursued)) {
    return fail(ErrorCode::kConflict, "event '{}' while pursuing goal {}, which is final (and forgotten), not active",
                event.cls, event.pursued);
  }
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
  const GoalId source = pursued->id;  // `pursued` may dangle once instances are added
  for (const Trigger* t : fired) {
    const GoalClass* to = model_.find_goal(t->to);
    CADRE_EXPECTS(to != nullptr);
    if (t->negative) {
      // The live instances of `to` that match, in id order; one removed with an earlier one's
      // subtree is skipped.
      std::vector<GoalId> matching;
      if (auto live = live_by_class_.find(t->to); live != live_by_class_.end()) {
        for (GoalId id : live->second) {
          if (matches_common(event.params, instances_.at(id).params)) matching.push_back(id);
        }
      }
      for (GoalId id : matching) {
        if (is_final(instances_.at(id).state)) continue;
        set_state(id, GoalState::kRemoved, p);
        finish_subtree(id, GoalState::kRemoved, p);
      }
      continue;
    }
    // Attach under the nearest ancestor-or-self of the pursued goal of the parent class.
    std::optional<GoalId> parent;
    for (const GoalInstance* cur = &instances_.at(source); cur != nullptr;
         cur = cur->parent ? &instances_.at(*cur->parent) : nullptr) {
      if (to->parent && cur->cls == *to->parent) {
        parent = cur->id;
        break;
      }
    }
    CADRE_EXPECTS(parent.has_value());  // validate() guarantees the parent class is an ancestor
    Params params;
    for (const auto& spec : to->params) params.emplace(spec.name, event.params.at(spec.name));
    if (!is_duplicate(*parent, t->to, params)) create(t->to, std::move(params), parent, p);
  }
  settle(p);
  return finish(p);
}

Result<ActiveChanges> GoalTree::achieved(GoalId goal) {
  const GoalInstance* g = find(goal);
  if (g == nullptr && forgotten(goal)) {
    return fail(ErrorCode::kConflict, "achieved: goal {} is final (and forgotten), not active", goal);
  }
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
  if (g == nullptr && forgotten(goal)) {
    return fail(ErrorCode::kConflict, "failed: goal {} is already final (and forgotten)", goal);
  }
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

// --- forgetting final instances (the rules are in the header) --------------------------------

bool GoalTree::forgettable(GoalId id) const {
  const GoalInstance* g = find(id);
  if (g == nullptr || !is_final(g->state) || !g->children.empty()) return false;  // (a)
  if (g->parent) {                                                                 // (b)
    const GoalInstance& parent = instances_.at(*g->parent);
    if (!is_final(parent.state) && g->state != GoalState::kRemoved) {
      auto it = child_states_.find(parent.id.value);
      if (it == child_states_.end() || it->second[slot(g->state)] < 2) return false;
    }
  }
  if (g->state == GoalState::kFailed) {                                            // (c)
    for (std::size_t i = 0; i < model_.precedences.size(); ++i) {
      if (model_.precedences[i].before != g->cls) continue;
      for (const GoalInstance* cur = g->parent ? find(*g->parent) : nullptr; cur != nullptr;
           cur = cur->parent ? find(*cur->parent) : nullptr) {
        if (cur->cls != precedence_lca_[i] || is_final(cur->state)) continue;
        auto it = precedence_scopes_.find({i, cur->id});
        if (it == precedence_scopes_.end() || it->second.failed < 2) return false;
      }
    }
  }
  return true;
}

std::vector<GoalInstance> GoalTree::forget(GoalId id, const std::function<bool(GoalId)>& keep) {
  std::vector<GoalInstance> out;
  const GoalInstance* top = find(id);
  if (top == nullptr || !is_final(top->state)) return out;
  forget_subtree(id, keep, out);
  std::sort(out.begin(), out.end(), [](const GoalInstance& a, const GoalInstance& b) { return a.id < b.id; });
  return out;
}

void GoalTree::forget_subtree(GoalId id, const std::function<bool(GoalId)>& keep, std::vector<GoalInstance>& out) {
  // Under a final instance everything is final once settled (a live one would just stay, and
  // so its ancestors); the depth is at most the class tree's.
  const std::vector<GoalId> children = instances_.at(id).children;  // a copy: forgetting edits it
  for (GoalId c : children) forget_subtree(c, keep, out);
  if ((keep && keep(id)) || !forgettable(id)) return;
  GoalInstance& g = instances_.at(id);
  index(g, false);  // while its ancestors are still there: the precedence counts walk them
  if (g.parent) {
    std::vector<GoalId>& siblings = instances_.at(*g.parent).children;
    auto it = std::find(siblings.begin(), siblings.end(), id);
    CADRE_EXPECTS(it != siblings.end());
    siblings.erase(it);
  }
  if (auto it = child_states_.find(id.value); it != child_states_.end()) {
    for (std::size_t n : it->second) CADRE_EXPECTS(n == 0);  // its children have gone first
    child_states_.erase(it);
  }
  out.push_back(std::move(instances_.extract(id).mapped()));
}

const GoalInstance* GoalTree::find(GoalId id) const {
  auto it = instances_.find(id);
  return it == instances_.end() ? nullptr : &it->second;
}

std::vector<GoalId> GoalTree::in_state(GoalState s) const {
  const std::set<GoalId>& ids = by_state_[slot(s)];
  return {ids.begin(), ids.end()};
}

std::vector<GoalId> GoalTree::active_leaves() const { return {active_leaves_.begin(), active_leaves_.end()}; }

Result<GoalTree> GoalTree::restore(const GoalModel& model, std::vector<GoalInstance> instances, GoalId next_id) {
  GoalTree tree{model};
  // Ids were issued (next_id > 1): started, even if every instance has been forgotten since.
  tree.started_ = !instances.empty() || next_id.value > 1;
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
  // Every child named once, by its own parent: the children lists are the inverse of the
  // parent links (the child counts below, and the rules, rely on it).
  std::set<GoalId> listed;
  for (const auto& [id, g] : tree.instances_) {
    for (GoalId c : g.children) {
      const GoalInstance* child = tree.find(c);
      if (child == nullptr || child->parent != id) {
        return fail(ErrorCode::kInvalidInput, "restore: goal {} lists {} as a child, whose parent it is not",
                    id, c);
      }
      if (!listed.insert(c).second) {
        return fail(ErrorCode::kInvalidInput, "restore: goal {} is listed as a child twice", c);
      }
    }
  }
  // No cycle: every instance is reached from a root through the children lists.
  std::size_t reached = 0;
  std::vector<GoalId> stack;
  for (const auto& [id, g] : tree.instances_) {
    if (!g.parent) stack.push_back(id);
  }
  while (!stack.empty()) {
    const GoalId id = stack.back();
    stack.pop_back();
    ++reached;
    for (GoalId c : tree.instances_.at(id).children) stack.push_back(c);
  }
  if (reached != tree.instances_.size()) {
    return fail(ErrorCode::kInvalidInput, "restore: the parent links of the snapshot form a cycle");
  }
  for (const auto& [id, g] : tree.instances_) tree.index(g, true);
  tree.unsettled_ = true;  // a snapshot need not be settled: the next settle() looks at everything
  return tree;
}

}  // namespace cadre::reorg
