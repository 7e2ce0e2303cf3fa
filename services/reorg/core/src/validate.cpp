// validate(GoalModel) and validate(Organization): the model rules, checked once at load time.
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>

#include <fmt/format.h>

#include "cadre/reorg/goal_model.hpp"
#include "cadre/reorg/organization.hpp"

namespace cadre::reorg {
namespace {

class Reporter {
 public:
  explicit Reporter(std::vector<Diagnostic>& out) : out_(out) {}
  template <typename... Args>
  void error(const SourceLocation& where, fmt::format_string<Args...> f, Args&&... args) {
    out_.push_back({Diagnostic::Severity::kError, where, fmt::format(f, std::forward<Args>(args)...)});
  }
  template <typename... Args>
  void warning(const SourceLocation& where, fmt::format_string<Args...> f, Args&&... args) {
    out_.push_back({Diagnostic::Severity::kWarning, where, fmt::format(f, std::forward<Args>(args)...)});
  }

 private:
  std::vector<Diagnostic>& out_;
};

bool in_unit_range(double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; }

const ParamSpec* find_param(const std::vector<ParamSpec>& params, const std::string& name) {
  auto it = std::find_if(params.begin(), params.end(), [&](const ParamSpec& p) { return p.name == name; });
  return it == params.end() ? nullptr : &*it;
}

void check_unique_params(const std::vector<ParamSpec>& params, std::string_view owner, Reporter& r) {
  std::set<std::string> seen;
  for (const auto& p : params) {
    if (!seen.insert(p.name).second) r.error(p.where, "parameter '{}' of {} is declared twice", p.name, owner);
  }
}

// The tree: unique ids, known children, one parent each, no cycles, everything under the root.
void check_tree(const GoalModel& m, Reporter& r) {
  std::set<GoalClassId> ids;
  for (const auto& g : m.goals) {
    if (!ids.insert(g.id).second) r.error(g.where, "goal class '{}' is declared twice", g.id);
    check_unique_params(g.params, fmt::format("goal class '{}'", g.id), r);
  }
  const GoalClass* root = m.find_goal(m.root);
  if (root == nullptr) {
    r.error({}, "the root goal class '{}' is not declared", m.root);
    return;
  }
  std::map<GoalClassId, GoalClassId> parent_of;
  for (const auto& g : m.goals) {
    std::set<GoalClassId> listed;
    for (const auto& c : g.children) {
      if (m.find_goal(c) == nullptr) {
        r.error(g.where, "goal class '{}' has an unknown child '{}'", g.id, c);
        continue;
      }
      if (!listed.insert(c).second) r.error(g.where, "goal class '{}' lists child '{}' twice", g.id, c);
      if (c == m.root) r.error(g.where, "the root '{}' cannot be the child of '{}'", c, g.id);
      auto [it, inserted] = parent_of.emplace(c, g.id);
      if (!inserted && it->second != g.id) {
        r.error(g.where, "goal class '{}' is a child of both '{}' and '{}'; a goal has one parent", c,
                it->second, g.id);
      }
    }
  }
  // Reachability from the root (also finds decomposition cycles: they are unreachable).
  std::set<GoalClassId> reached;
  std::vector<GoalClassId> stack{m.root};
  while (!stack.empty()) {
    GoalClassId id = stack.back();
    stack.pop_back();
    if (!reached.insert(id).second) continue;
    if (const GoalClass* g = m.find_goal(id)) {
      for (const auto& c : g->children) stack.push_back(c);
    }
  }
  for (const auto& g : m.goals) {
    if (!reached.contains(g.id)) {
      r.error(g.where, "goal class '{}' is not reachable from the root '{}' (or is in a decomposition cycle)",
              g.id, m.root);
    }
  }
  if (!root->params.empty()) {
    r.error(root->where, "the root '{}' is created by the initial trigger and cannot have parameters", m.root);
  }
}

void check_events(const GoalModel& m, Reporter& r) {
  std::set<EventClassId> ids;
  for (const auto& e : m.events) {
    if (!ids.insert(e.id).second) r.error(e.where, "event class '{}' is declared twice", e.id);
    check_unique_params(e.params, fmt::format("event class '{}'", e.id), r);
  }
}

void check_triggers(const GoalModel& m, Reporter& r) {
  for (const auto& t : m.triggers) {
    const GoalClass* from = m.find_goal(t.from);
    const GoalClass* to = m.find_goal(t.to);
    const EventClass* ev = m.find_event(t.event);
    if (from == nullptr) r.error(t.where, "trigger from unknown goal class '{}'", t.from);
    if (to == nullptr) r.error(t.where, "trigger to unknown goal class '{}'", t.to);
    if (ev == nullptr) r.error(t.where, "trigger on unknown event class '{}'", t.event);
    if (from == nullptr || to == nullptr || ev == nullptr) continue;
    if (t.removes_all && !t.negative) {
      r.error(t.where, "'removes_all' on a positive trigger (on '{}' to '{}'): it belongs to negative triggers only",
              t.event, t.to);
    }
    if (t.negative) {
      const bool shares = std::any_of(to->params.begin(), to->params.end(),
                                      [&](const ParamSpec& p) { return find_param(ev->params, p.name) != nullptr; });
      if (!shares && !t.removes_all) {
        r.error(t.where,
                "negative trigger on '{}' shares no parameter with '{}', so one event would remove every '{}' "
                "instance; give the event a parameter of '{}' to match on, or say 'removes_all: true'",
                t.event, t.to, t.to, t.to);
      } else if (shares && t.removes_all) {
        r.error(t.where,
                "negative trigger on '{}' has 'removes_all: true' but shares parameters with '{}', so it "
                "removes only the matching instances; drop 'removes_all'",
                t.event, t.to);
      }
      continue;
    }
    if (t.to == m.root) {
      r.error(t.where, "the root '{}' is created by the initial trigger and cannot be triggered", t.to);
      continue;
    }
    if (to->parent && !m.is_ancestor_or_self(*to->parent, t.from)) {
      r.error(t.where,
              "trigger {} -> {}: the new instance goes under a '{}' instance, which must be '{}' itself or "
              "one of its ancestors",
              t.from, t.to, *to->parent, t.from);
    }
    for (const auto& p : to->params) {
      const ParamSpec* supplied = find_param(ev->params, p.name);
      if (supplied == nullptr) {
        r.error(t.where, "event '{}' does not supply parameter '{}' that goal class '{}' needs", t.event,
                p.name, t.to);
      } else if (supplied->type != p.type) {
        r.error(t.where, "event '{}' supplies '{}' as {}, but goal class '{}' needs {}", t.event, p.name,
                to_string(supplied->type), t.to, to_string(p.type));
      }
    }
  }
}

// Non-triggered children are created with their parent and inherit its parameters by name.
void check_inheritance(const GoalModel& m, Reporter& r) {
  for (const auto& g : m.goals) {
    if (!g.parent || m.is_event_triggered(g.id)) continue;
    const GoalClass* parent = m.find_goal(*g.parent);
    if (parent == nullptr) continue;
    for (const auto& p : g.params) {
      const ParamSpec* inherited = find_param(parent->params, p.name);
      if (inherited == nullptr) {
        r.error(p.where,
                "goal class '{}' is created with its parent '{}' (no trigger creates it), so its parameter "
                "'{}' must be a parameter of '{}'",
                g.id, parent->id, p.name, parent->id);
      } else if (inherited->type != p.type) {
        r.error(p.where, "parameter '{}' of '{}' is {} but its parent '{}' has it as {}", p.name, g.id,
                to_string(p.type), parent->id, to_string(inherited->type));
      }
    }
  }
}

void check_precedence(const GoalModel& m, Reporter& r) {
  // Edges: precedence before -> after; positive trigger from -> to.
  std::map<GoalClassId, std::vector<std::pair<GoalClassId, bool>>> edges;  // bool: is precedence
  for (const auto& p : m.precedences) {
    bool ok = true;
    if (m.find_goal(p.before) == nullptr) {
      r.error(p.where, "precedence names unknown goal class '{}'", p.before);
      ok = false;
    }
    if (m.find_goal(p.after) == nullptr) {
      r.error(p.where, "precedence names unknown goal class '{}'", p.after);
      ok = false;
    }
    if (!ok) continue;
    if (p.before == p.after) {
      r.error(p.where, "precedence cycle: '{}' precedes itself", p.before);
      continue;
    }
    if (m.is_ancestor_or_self(p.after, p.before)) {
      r.error(p.where, "goal class '{}' precedes its ancestor '{}'", p.before, p.after);
      continue;
    }
    if (m.is_ancestor_or_self(p.before, p.after)) {
      r.error(p.where, "goal class '{}' precedes its descendant '{}', which it needs to be achieved", p.before,
              p.after);
      continue;
    }
    edges[p.before].push_back({p.after, true});
  }
  for (const auto& t : m.triggers) {
    if (!t.negative) edges[t.from].push_back({t.to, false});
  }
  // For each precedence edge u -> v: a path v ~> u closes a cycle through it.
  auto reaches = [&](const GoalClassId& start, const GoalClassId& target, bool precedence_only) {
    std::set<GoalClassId> seen;
    std::vector<GoalClassId> stack{start};
    while (!stack.empty()) {
      GoalClassId id = stack.back();
      stack.pop_back();
      if (id == target) return true;
      if (!seen.insert(id).second) continue;
      auto it = edges.find(id);
      if (it == edges.end()) continue;
      for (const auto& [next, is_prec] : it->second) {
        if (is_prec || !precedence_only) stack.push_back(next);
      }
    }
    return false;
  };
  for (const auto& p : m.precedences) {
    if (m.find_goal(p.before) == nullptr || m.find_goal(p.after) == nullptr || p.before == p.after) continue;
    if (reaches(p.after, p.before, true)) {
      r.error(p.where, "precedence cycle through '{}' -> '{}'", p.before, p.after);
    } else if (reaches(p.after, p.before, false)) {
      r.error(p.where,
              "mixed trigger/precedence cycle through '{}' -> '{}': '{}' instances are triggered only "
              "while pursuing goals that wait for them",
              p.before, p.after, p.before);
    }
  }
}

void check_omacs(const Organization& org, Reporter& r) {
  std::set<CapabilityId> caps;
  for (const auto& c : org.capabilities) {
    if (!caps.insert(c.id).second) r.error(c.where, "capability '{}' is declared twice", c.id);
  }
  std::set<RoleId> roles;
  std::set<GoalClassId> achieved_leaves;
  for (const auto& role : org.roles) {
    if (!roles.insert(role.id).second) r.error(role.where, "role '{}' is declared twice", role.id);
    std::set<CapabilityId> required;
    for (const auto& c : role.requires_caps) {
      if (!caps.contains(c)) r.error(role.where, "role '{}' requires unknown capability '{}'", role.id, c);
      if (!required.insert(c).second) r.error(role.where, "role '{}' requires '{}' twice", role.id, c);
    }
    for (const auto& [goal, v] : role.achieves) {
      const GoalClass* g = org.goals.find_goal(goal);
      if (g == nullptr) {
        r.error(role.where, "role '{}' achieves unknown goal class '{}'", role.id, goal);
        continue;
      }
      if (!g->is_leaf()) {
        r.error(role.where, "role '{}' achieves '{}', which is not a leaf goal; agents pursue leaves", role.id,
                goal);
      }
      if (!in_unit_range(v)) r.error(role.where, "achieves({}, {}) = {} is outside [0, 1]", role.id, goal, v);
      if (v > 0.0) achieved_leaves.insert(goal);
    }
    for (const auto& [cap, w] : role.weights) {
      if (!required.contains(cap)) r.error(role.where, "role '{}' weights '{}', which it does not require", role.id, cap);
      if (!std::isfinite(w) || w < 0.0) r.error(role.where, "role '{}' weight of '{}' must be >= 0", role.id, cap);
    }
  }
  std::set<AgentTypeId> types;
  for (const auto& t : org.agent_types) {
    if (!types.insert(t.id).second) r.error(t.where, "agent type '{}' is declared twice", t.id);
    for (const auto& [cap, v] : t.possesses) {
      if (!caps.contains(cap)) r.error(t.where, "agent type '{}' possesses unknown capability '{}'", t.id, cap);
      if (!in_unit_range(v)) r.error(t.where, "possesses({}, {}) = {} is outside [0, 1]", t.id, cap, v);
    }
  }
  for (const auto& g : org.goals.goals) {
    if (g.is_leaf() && !achieved_leaves.contains(g.id)) {
      r.warning(g.where, "leaf goal '{}' is achieved by no role: it will always be unassignable", g.id);
    }
  }
  const auto& a = org.policies.assignment;
  if (a.max_goals_per_agent && *a.max_goals_per_agent < 1) {
    r.error({}, "max_goals_per_agent must be at least 1, not {}", *a.max_goals_per_agent);
  }
  for (const auto& rr : a.role_restrictions) {
    if (!roles.contains(rr.role)) r.error(rr.where, "role restriction on unknown role '{}'", rr.role);
    for (const auto& t : rr.types) {
      if (!types.contains(t)) r.error(rr.where, "role restriction names unknown agent type '{}'", t);
    }
  }
  for (const auto& pin : a.pins) {
    const GoalClass* g = org.goals.find_goal(pin.goal_class);
    if (g == nullptr) {
      r.error(pin.where, "pin on unknown goal class '{}'", pin.goal_class);
    } else if (!g->is_leaf()) {
      r.error(pin.where, "pin on '{}', which is not a leaf goal", pin.goal_class);
    }
  }
  const double th = org.policies.reorganization.degrade_threshold;
  if (!in_unit_range(th)) r.error({}, "degrade_threshold {} is outside [0, 1]", th);
  for (const auto& b : org.policies.behavioural) {
    const bool known_on = b.on == "unassignable" || b.on == "agent_lost" || b.on == "reorganized" ||
                          org.goals.find_event(EventClassId{b.on}) != nullptr;
    if (!known_on) {
      r.error(b.where, "behavioural policy on '{}': expected an event class, 'unassignable', 'agent_lost' or 'reorganized'", b.on);
    }
    if (b.action != "escalate" && b.action != "log") {
      r.error(b.where, "behavioural policy action '{}': expected 'escalate' or 'log'", b.action);
    }
  }
}

}  // namespace

std::vector<Diagnostic> validate(const GoalModel& model) {
  std::vector<Diagnostic> out;
  Reporter r{out};
  check_tree(model, r);
  if (has_errors(out)) return out;  // the remaining checks walk the tree
  check_events(model, r);
  check_triggers(model, r);
  check_inheritance(model, r);
  check_precedence(model, r);
  return out;
}

std::vector<Diagnostic> validate(const Organization& org) {
  std::vector<Diagnostic> out = validate(org.goals);
  Reporter r{out};
  check_omacs(org, r);
  return out;
}

}  // namespace cadre::reorg
