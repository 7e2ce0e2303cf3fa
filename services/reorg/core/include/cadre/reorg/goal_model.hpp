// GMoDS specification model: goal classes, event classes, parameters, AND/OR decomposition,
// triggers, negative triggers and precedence (paper section 2.2.1).
//
//   GoalModel m;                        // usually built by cadre::reorg::config::load_organization
//   m.root = GoalClassId{"MonitorIEDs"};
//   m.goals.push_back({.id = m.root, .decomposition = Decomposition::kAnd, ...});
//   std::vector<Diagnostic> d = validate(m);   // errors and warnings, each with its location
//
// A GoalModel is plain data. `validate` must report no error before a GoalTree is built from it.
// Thread-safety: immutable after validation; share it freely between threads.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "cadre/reorg/ids.hpp"
#include "cadre/reorg/value.hpp"

namespace cadre::reorg {

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::kString;
  SourceLocation where;
};

enum class Decomposition { kAnd, kOr };

struct GoalClass {
  GoalClassId id;
  std::vector<ParamSpec> params;
  std::optional<GoalClassId> parent;    // filled by GoalModel::link(); empty for the root
  std::vector<GoalClassId> children;    // in declaration order; empty for a leaf
  Decomposition decomposition = Decomposition::kAnd;  // meaningful only with children
  std::string description;
  SourceLocation where;

  [[nodiscard]] bool is_leaf() const { return children.empty(); }
};

struct EventClass {
  EventClassId id;
  std::vector<ParamSpec> params;
  std::string description;
  SourceLocation where;
};

// triggers(from -> to on event): while pursuing an instance of `from`, `event` creates an
// instance of `to` whose parameters come from the event.  With `negative`, instances of `to`
// whose parameters match the event's are removed instead. A negative trigger whose event shares
// no parameter with `to` removes every live instance of `to`; validation requires it to say so
// with `removes_all` (and refuses `removes_all` anywhere else).
struct Trigger {
  GoalClassId from;
  GoalClassId to;
  EventClassId event;
  bool negative = false;
  SourceLocation where;
  bool removes_all = false;
};

// precedes(before, after): no agent works on an `after` instance until the `before` instances
// in its scope (see GoalTree) are achieved.
struct Precedence {
  GoalClassId before;
  GoalClassId after;
  SourceLocation where;
};

struct GoalModel {
  GoalClassId root;
  std::vector<GoalClass> goals;
  std::vector<EventClass> events;
  std::vector<Trigger> triggers;
  std::vector<Precedence> precedences;

  // Fills each child's `parent` from the parents' `children` lists. Call once after building.
  void link();

  [[nodiscard]] const GoalClass* find_goal(const GoalClassId& id) const;
  [[nodiscard]] const EventClass* find_event(const EventClassId& id) const;
  // True when some positive trigger creates instances of `id` (so the initial trigger skips it).
  [[nodiscard]] bool is_event_triggered(const GoalClassId& id) const;
  // True when `ancestor` is `descendant` or one of its ancestors in the specification tree.
  [[nodiscard]] bool is_ancestor_or_self(const GoalClassId& ancestor, const GoalClassId& descendant) const;
  [[nodiscard]] std::vector<GoalClassId> leaves() const;
};

struct Diagnostic {
  enum class Severity { kError, kWarning };
  Severity severity = Severity::kError;
  SourceLocation where;
  std::string message;
};

// "file:line:col: error: message"
[[nodiscard]] std::string to_string(const Diagnostic& d);
[[nodiscard]] bool has_errors(const std::vector<Diagnostic>& diagnostics);

// Checks the rules of GMoDS (paper 2.2.1) and cadre's own:
//  - every name used is declared, once; the root exists and every goal is reachable from it;
//  - a goal class has one parent; decomposition only on goals with children;
//  - no precedence cycle; no mixed trigger/precedence cycle; no goal precedes its ancestor;
//  - a positive trigger supplies (from the event) every parameter of the goal it creates, with
//    the declared type; `to`'s parent is `from` or an ancestor of `from` (where the new instance
//    is attached); the root is never triggered;
//  - a non-triggered child can inherit each of its parameters from its parent.
// Complexity O(G^2 + T + P) for G goal classes. Pure.
[[nodiscard]] std::vector<Diagnostic> validate(const GoalModel& model);

}  // namespace cadre::reorg
