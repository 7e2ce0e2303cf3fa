#include "cadre/reorg/goal_model.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace cadre::reorg {

void GoalModel::link() {
  for (auto& g : goals) g.parent.reset();
  for (const auto& parent : goals) {
    for (const auto& child_id : parent.children) {
      auto it = std::find_if(goals.begin(), goals.end(), [&](const GoalClass& c) { return c.id == child_id; });
      if (it != goals.end() && !it->parent) it->parent = parent.id;
    }
  }
}

const GoalClass* GoalModel::find_goal(const GoalClassId& id) const {
  auto it = std::find_if(goals.begin(), goals.end(), [&](const GoalClass& g) { return g.id == id; });
  return it == goals.end() ? nullptr : &*it;
}

const EventClass* GoalModel::find_event(const EventClassId& id) const {
  auto it = std::find_if(events.begin(), events.end(), [&](const EventClass& e) { return e.id == id; });
  return it == events.end() ? nullptr : &*it;
}

bool GoalModel::is_event_triggered(const GoalClassId& id) const {
  return std::any_of(triggers.begin(), triggers.end(),
                     [&](const Trigger& t) { return !t.negative && t.to == id; });
}

bool GoalModel::is_ancestor_or_self(const GoalClassId& ancestor, const GoalClassId& descendant) const {
  const GoalClass* g = find_goal(descendant);
  for (std::size_t guard = 0; g != nullptr && guard <= goals.size(); ++guard) {
    if (g->id == ancestor) return true;
    if (!g->parent) return false;
    g = find_goal(*g->parent);
  }
  return false;
}

std::vector<GoalClassId> GoalModel::leaves() const {
  std::vector<GoalClassId> out;
  for (const auto& g : goals) {
    if (g.is_leaf()) out.push_back(g.id);
  }
  return out;
}

std::string to_string(const Diagnostic& d) {
  const char* kind = d.severity == Diagnostic::Severity::kError ? "error" : "warning";
  if (d.where.line > 0) {
    return fmt::format("{}:{}:{}: {}: {}", d.where.file, d.where.line, d.where.column, kind, d.message);
  }
  if (!d.where.file.empty()) return fmt::format("{}: {}: {}", d.where.file, kind, d.message);
  return fmt::format("{}: {}", kind, d.message);
}

bool has_errors(const std::vector<Diagnostic>& diagnostics) {
  return std::any_of(diagnostics.begin(), diagnostics.end(),
                     [](const Diagnostic& d) { return d.severity == Diagnostic::Severity::kError; });
}

}  // namespace cadre::reorg
