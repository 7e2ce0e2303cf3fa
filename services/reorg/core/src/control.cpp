#include "cadre/reorg/control.hpp"

#include <algorithm>
#include <set>

namespace cadre::reorg {
namespace {
template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
}  // namespace

std::string_view to_string(StepMode m) {
  switch (m) {
    case StepMode::kNone: return "none";
    case StepMode::kPartial: return "partial";
    case StepMode::kFull: return "full";
  }
  return "none";
}

std::string describe(const Input& in) {
  return std::visit(
      Overloaded{
          [](const AppEvent& e) { return fmt::format("event {}({}) from goal {}", e.cls, to_string(e.params), e.pursued); },
          [](const GoalAchieved& g) { return fmt::format("achieved(goal {})", g.goal); },
          [](const GoalFailed& g) { return fmt::format("failed(goal {})", g.goal); },
          [](const AgentJoined& a) { return fmt::format("agent {} joined", a.agent.id); },
          [](const AgentLost& a) { return fmt::format("agent {} lost", a.agent); },
          [](const PossessesChanged& p) {
            return fmt::format("possesses({}, {}) = {:g}", p.agent, p.capability, p.value);
          },
          [](const Decommission& d) { return fmt::format("decommission {}", d.agent); },
          [](const Readmit& r) { return fmt::format("readmit {}", r.agent); },
          [](const PinGoal& p) { return fmt::format("pin goal {} to {}", p.goal, p.agent); },
          [](const UnpinGoal& u) { return fmt::format("unpin goal {}", u.goal); },
          [](const ForbidRole& f) { return fmt::format("forbid {} to {}", f.role, f.agent); },
          [](const AllowRole& a) { return fmt::format("allow {} to {}", a.role, a.agent); },
          [](const Reorganize& r) { return fmt::format("reorganize ({})", to_string(r.mode)); },
      },
      in);
}

// What an input changed, decided before the reorganization runs.
struct ControlComponent::Plan {
  ActiveChanges goals;
  bool agents_or_policies_changed = false;
  bool potentials_stale = false;  // a possesses change: kept assignments' potentials recomputed
  std::optional<ReorgMode> forced_mode;
  // An agent recovered or the operator asked for a full reorganization: rebalance the workload
  // (a full reorganization with ReorgProblem::rebalance) under the policy least_workload.
  bool rebalance = false;
  std::set<GoalId> orphaned;  // assignments to drop and place again
  std::vector<std::pair<std::string, std::string>> notices;  // (on, text)
};

ControlComponent::ControlComponent(Organization org)
    : org_(std::make_unique<Organization>(std::move(org))),
      tree_(std::make_unique<GoalTree>(org_->goals)) {}
ControlComponent::ControlComponent(ControlComponent&&) noexcept = default;
ControlComponent& ControlComponent::operator=(ControlComponent&&) noexcept = default;
ControlComponent::~ControlComponent() = default;

Result<void> ControlComponent::add_agent(Agent agent) {
  if (agent.id.empty()) return fail(ErrorCode::kInvalidInput, "an agent needs an id");
  if (agents_.contains(agent.id)) return fail(ErrorCode::kConflict, "agent '{}' is already in the team", agent.id);
  for (const auto& t : agent.types) {
    if (org_->find_type(t) == nullptr) {
      return fail(ErrorCode::kNotFound, "agent '{}' has unknown agent type '{}'", agent.id, t);
    }
  }
  for (const auto& [cap, v] : agent.possesses) {
    if (org_->find_capability(cap) == nullptr) {
      return fail(ErrorCode::kNotFound, "agent '{}' possesses unknown capability '{}'", agent.id, cap);
    }
    if (!(v >= 0.0 && v <= 1.0)) {
      return fail(ErrorCode::kInvalidInput, "possesses({}, {}) = {} is outside [0, 1]", agent.id, cap, v);
    }
  }
  const AgentId id = agent.id;
  agents_.emplace(id, AgentRecord{std::move(agent), true, false});
  return {};
}

std::vector<Agent> ControlComponent::available_agents() const {
  std::vector<Agent> out;
  for (const auto& [id, rec] : agents_) {
    if (rec.available()) out.push_back(rec.agent);
  }
  return out;
}

std::vector<GoalToAssign> ControlComponent::active_goals() const {
  std::vector<GoalToAssign> out;
  for (GoalId id : tree_->active_leaves()) {
    const GoalInstance* g = tree_->find(id);
    out.push_back({id, g->cls, g->params});
  }
  return out;
}

std::vector<GoalId> ControlComponent::unassignable() const {
  // Both in goal order: one pass.
  std::vector<GoalId> out;
  std::size_t i = 0;
  for (const auto& g : active_) {
    while (i < assignments_.size() && assignments_[i].goal < g.id) ++i;
    if (i == assignments_.size() || assignments_[i].goal != g.id) out.push_back(g.id);
  }
  return out;
}

Score ControlComponent::oaf() const {
  Score s = 0;
  for (const auto& a : assignments_) s += a.potential;
  return s;
}

void ControlComponent::notify(StepReport& report, const std::string& on, const std::string& text) const {
  for (const auto& b : org_->policies.behavioural) {
    if (b.on == on) report.notices.push_back({on, b.action, text});
  }
}

Result<StepReport> ControlComponent::start() {
  auto changes = tree_->initial_trigger();
  if (!changes) return std::unexpected(changes.error());
  Plan p;
  p.goals = *changes;
  p.forced_mode = ReorgMode::kFull;
  return run(std::move(p));
}

Result<StepReport> ControlComponent::apply(const Input& input) {
  if (!started()) return fail(ErrorCode::kConflict, "'{}' before the organization started", describe(input));
  auto p = plan(input);
  if (!p) return std::unexpected(p.error());
  return run(std::move(*p));
}

Result<void> ControlComponent::defer(const Input& input) {
  if (!started()) return fail(ErrorCode::kConflict, "'{}' before the organization started", describe(input));
  auto p = plan(input);
  if (!p) return std::unexpected(p.error());
  if (!deferred_) {
    deferred_ = std::make_unique<Plan>(std::move(*p));
    return {};
  }
  // One plan for the batch: the union of what each input asks for.
  Plan& into = *deferred_;
  auto append = [](std::vector<GoalId>& to, const std::vector<GoalId>& from) { to.insert(to.end(), from.begin(), from.end()); };
  append(into.goals.added, p->goals.added);
  append(into.goals.removed, p->goals.removed);
  append(into.goals.created, p->goals.created);
  append(into.goals.changed, p->goals.changed);
  into.agents_or_policies_changed = into.agents_or_policies_changed || p->agents_or_policies_changed;
  into.potentials_stale = into.potentials_stale || p->potentials_stale;
  into.rebalance = into.rebalance || p->rebalance;
  if (p->forced_mode) {
    into.forced_mode = into.forced_mode == ReorgMode::kFull ? ReorgMode::kFull : *p->forced_mode;
  }
  into.orphaned.insert(p->orphaned.begin(), p->orphaned.end());
  into.notices.insert(into.notices.end(), p->notices.begin(), p->notices.end());
  return {};
}

StepReport ControlComponent::flush() {
  if (!deferred_) return {};
  Plan p = std::move(*deferred_);
  deferred_.reset();
  // A goal may have entered and left Active within the batch: each list once, in id order.
  for (auto* list : {&p.goals.added, &p.goals.removed, &p.goals.created, &p.goals.changed}) {
    std::sort(list->begin(), list->end());
    list->erase(std::unique(list->begin(), list->end()), list->end());
  }
  auto r = run(std::move(p));
  CADRE_EXPECTS(r.has_value());  // run() reports failures in the report, never as an error
  return std::move(*r);
}

Result<ControlComponent::Plan> ControlComponent::plan(const Input& input) {
  Plan p;
  auto agent_of = [&](const AgentId& id) -> Result<AgentRecord*> {
    auto it = agents_.find(id);
    if (it == agents_.end()) return fail(ErrorCode::kNotFound, "unknown agent '{}'", id);
    return &it->second;
  };
  auto goal_changes = [&](Result<ActiveChanges> r) -> Result<Plan> {
    if (!r) return std::unexpected(r.error());
    p.goals = std::move(*r);
    return p;
  };
  return std::visit(
      Overloaded{
          [&](const AppEvent& e) -> Result<Plan> {
            // Behavioural policies keyed by an event class fire when such an event occurs.
            p.notices.emplace_back(e.cls.value(), fmt::format("event {}({}) from goal {}", e.cls, to_string(e.params), e.pursued));
            return goal_changes(tree_->occurred(e));
          },
          [&](const GoalAchieved& g) -> Result<Plan> { return goal_changes(tree_->achieved(g.goal)); },
          [&](const GoalFailed& g) -> Result<Plan> { return goal_changes(tree_->failed(g.goal)); },
          [&](const AgentJoined& j) -> Result<Plan> {
            auto it = agents_.find(j.agent.id);
            if (it == agents_.end()) {
              if (auto ok = add_agent(j.agent); !ok) return std::unexpected(ok.error());
            } else {
              if (it->second.live) return fail(ErrorCode::kConflict, "agent '{}' is already live", j.agent.id);
              it->second.live = true;  // it comes back with the state it announces
              it->second.agent.possesses = j.agent.possesses;
            }
            p.agents_or_policies_changed = true;
            p.rebalance = true;
            return p;
          },
          [&](const AgentLost& l) -> Result<Plan> {
            auto rec = agent_of(l.agent);
            if (!rec) return std::unexpected(rec.error());
            if (!(*rec)->live) return fail(ErrorCode::kConflict, "agent '{}' is already lost", l.agent);
            (*rec)->live = false;
            p.agents_or_policies_changed = true;
            p.notices.emplace_back("agent_lost", fmt::format("agent {} lost", l.agent));
            return p;
          },
          [&](const PossessesChanged& c) -> Result<Plan> {
            auto rec = agent_of(c.agent);
            if (!rec) return std::unexpected(rec.error());
            if (org_->find_capability(c.capability) == nullptr) {
              return fail(ErrorCode::kNotFound, "unknown capability '{}'", c.capability);
            }
            if (!(c.value >= 0.0 && c.value <= 1.0)) {
              return fail(ErrorCode::kInvalidInput, "possesses value {} is outside [0, 1]", c.value);
            }
            const double before = (*rec)->agent.possesses[c.capability];
            (*rec)->agent.possesses[c.capability] = c.value;
            p.agents_or_policies_changed = c.value > before;  // an improvement can help unassigned goals
            p.rebalance = c.value > before;                   // and can take work back from others
            p.potentials_stale = c.value != before;
            // Assignments this agent can no longer pursue well enough are orphaned.
            const double threshold = org_->policies.reorganization.degrade_threshold;
            for (const auto& a : assignments_) {
              if (a.agent != c.agent) continue;
              const Role* role = org_->find_role(a.role);
              const Score now = role == nullptr ? 0 : org_->potential((*rec)->agent, *role, tree_->find(a.goal)->cls);
              const Score then = potential_when_assigned_.contains(a.goal) ? potential_when_assigned_.at(a.goal) : a.potential;
              if (now == 0 || static_cast<double>(now) < threshold * static_cast<double>(then)) {
                p.orphaned.insert(a.goal);
              }
            }
            return p;
          },
          [&](const Decommission& d) -> Result<Plan> {
            auto rec = agent_of(d.agent);
            if (!rec) return std::unexpected(rec.error());
            if ((*rec)->decommissioned) return fail(ErrorCode::kConflict, "agent '{}' is already decommissioned", d.agent);
            (*rec)->decommissioned = true;
            p.agents_or_policies_changed = true;
            return p;
          },
          [&](const Readmit& r) -> Result<Plan> {
            auto rec = agent_of(r.agent);
            if (!rec) return std::unexpected(rec.error());
            if (!(*rec)->decommissioned) return fail(ErrorCode::kConflict, "agent '{}' is not decommissioned", r.agent);
            (*rec)->decommissioned = false;
            p.agents_or_policies_changed = true;
            p.rebalance = true;
            return p;
          },
          [&](const PinGoal& pin) -> Result<Plan> {
            const GoalInstance* g = tree_->find(pin.goal);
            if (g == nullptr && tree_->forgotten(pin.goal)) {
              return fail(ErrorCode::kConflict, "goal {} is final (and forgotten)", pin.goal);
            }
            if (g == nullptr) return fail(ErrorCode::kNotFound, "unknown goal {}", pin.goal);
            const GoalClass* cls = org_->goals.find_goal(g->cls);
            if (cls == nullptr || !cls->is_leaf()) {
              return fail(ErrorCode::kInvalidInput, "goal {} ({}) is not a leaf goal; only leaves are assigned", pin.goal, g->cls);
            }
            if (is_final(g->state)) return fail(ErrorCode::kConflict, "goal {} is {}", pin.goal, to_string(g->state));
            auto rec = agent_of(pin.agent);
            if (!rec) return std::unexpected(rec.error());
            auto& pins = org_->policies.assignment.pins;
            std::erase_if(pins, [&](const GoalPin& gp) { return goal_pins_.contains(pin.goal) && gp.goal_class == g->cls && gp.match == g->params; });
            pins.insert(pins.begin(), GoalPin{g->cls, g->params, pin.agent, {}});
            goal_pins_[pin.goal] = pin.agent;
            p.agents_or_policies_changed = true;
            p.orphaned.insert(pin.goal);
            return p;
          },
          [&](const UnpinGoal& u) -> Result<Plan> {
            if (!goal_pins_.contains(u.goal)) return fail(ErrorCode::kNotFound, "goal {} is not pinned", u.goal);
            const GoalInstance* g = tree_->find(u.goal);
            auto& pins = org_->policies.assignment.pins;
            auto it = std::find_if(pins.begin(), pins.end(), [&](const GoalPin& gp) {
              return gp.goal_class == g->cls && gp.match == g->params && gp.agent == goal_pins_.at(u.goal);
            });
            if (it != pins.end()) pins.erase(it);
            goal_pins_.erase(u.goal);
            p.agents_or_policies_changed = true;
            return p;
          },
          [&](const ForbidRole& f) -> Result<Plan> {
            if (org_->find_role(f.role) == nullptr) return fail(ErrorCode::kNotFound, "unknown role '{}'", f.role);
            auto rec = agent_of(f.agent);
            if (!rec) return std::unexpected(rec.error());
            if (!org_->may_play((*rec)->agent, f.role)) {
              return fail(ErrorCode::kConflict, "agent '{}' may already not play '{}'", f.agent, f.role);
            }
            org_->policies.assignment.role_restrictions.push_back({f.role, false, {f.agent}, {}, {}});
            p.agents_or_policies_changed = true;
            for (const auto& a : assignments_) {
              if (a.agent == f.agent && a.role == f.role) p.orphaned.insert(a.goal);
            }
            return p;
          },
          [&](const AllowRole& a) -> Result<Plan> {
            auto& rules = org_->policies.assignment.role_restrictions;
            auto it = std::find_if(rules.begin(), rules.end(), [&](const RoleRestriction& r) {
              return r.role == a.role && !r.only && r.agents == std::vector<AgentId>{a.agent} && r.types.empty();
            });
            if (it == rules.end()) {
              return fail(ErrorCode::kNotFound, "no operator restriction forbids '{}' to '{}'", a.role, a.agent);
            }
            rules.erase(it);
            p.agents_or_policies_changed = true;
            p.rebalance = true;
            return p;
          },
          [&](const Reorganize& r) -> Result<Plan> {
            p.forced_mode = r.mode;
            p.rebalance = r.mode == ReorgMode::kFull;
            return p;
          },
      },
      input);
}

namespace {
bool by_goal(const Assignment& x, const Assignment& y) { return x.goal < y.goal; }
}  // namespace

void ControlComponent::sync_active(const ActiveChanges& changes) {
  // active_ is kept equal to the tree's Active leaves, in id order: the goals that left Active
  // go, those that entered it (and are still there: a batch may do both) come in.
  if (!changes.removed.empty()) {
    std::erase_if(active_, [&](const GoalToAssign& g) {
      return std::binary_search(changes.removed.begin(), changes.removed.end(), g.id);
    });
  }
  const std::size_t old_size = active_.size();
  for (GoalId id : changes.added) {
    const GoalInstance* g = tree_->find(id);
    if (g == nullptr || g->state != GoalState::kActive) continue;
    const GoalClass* cls = org_->goals.find_goal(g->cls);
    if (cls != nullptr && cls->is_leaf()) active_.push_back({id, g->cls, g->params});
  }
  auto by_id = [](const GoalToAssign& x, const GoalToAssign& y) { return x.id < y.id; };
  if (old_size != active_.size() && !std::is_sorted(active_.begin(), active_.end(), by_id)) {
    std::sort(active_.begin(), active_.end(), by_id);
  }
#ifndef NDEBUG
  const std::vector<GoalId> leaves = tree_->active_leaves();
  CADRE_EXPECTS(leaves.size() == active_.size());
  for (std::size_t k = 0; k < leaves.size(); ++k) CADRE_EXPECTS(leaves[k] == active_[k].id);
#endif
}

bool ControlComponent::is_active_leaf(GoalId id) const {
  const auto it = std::lower_bound(active_.begin(), active_.end(), id,
                                   [](const GoalToAssign& g, GoalId v) { return g.id < v; });
  return it != active_.end() && it->id == id;
}

void ControlComponent::refresh_potentials(StepReport& report) {
  for (Assignment& a : assignments_) {
    const auto rec = agents_.find(a.agent);
    const Role* role = org_->find_role(a.role);
    const GoalInstance* g = tree_->find(a.goal);
    const Score now = rec == agents_.end() || role == nullptr || g == nullptr
                          ? 0
                          : org_->potential(rec->second.agent, *role, g->cls);
    if (now == a.potential) continue;
    a.potential = now;
    report.updated.push_back(a);
  }
}

Result<StepReport> ControlComponent::run(Plan plan) {
  StepReport report;
  report.goals = plan.goals;
  for (const auto& [on, text] : plan.notices) notify(report, on, text);
  sync_active(plan.goals);

  // 1. Withdraw what can no longer stand: goals that left Active, unavailable agents, orphans.
  // Nothing can fall when no goal left Active, no agent or policy changed and nothing is orphaned.
  const std::size_t had = assignments_.size();
  if (!plan.goals.removed.empty() || !plan.orphaned.empty() || plan.agents_or_policies_changed) {
    std::vector<Assignment> kept;
    kept.reserve(assignments_.size());
    for (auto& a : assignments_) {
      const auto rec = agents_.find(a.agent);
      const bool agent_ok = rec != agents_.end() && rec->second.available();
      if (is_active_leaf(a.goal) && agent_ok && !plan.orphaned.contains(a.goal)) {
        kept.push_back(std::move(a));
      } else {
        report.withdrawn.push_back(std::move(a));
      }
    }
    assignments_ = std::move(kept);
  }
  const bool lost_some = assignments_.size() != had;

  // 2. Decide whether and how to reorganize.
  const bool new_goals = !plan.goals.added.empty();
  const bool something_unassigned = assignments_.size() < active_.size();
  const bool rebalance = plan.rebalance && org_->policies.reorganization.least_workload;
  const bool reorganize_now = rebalance || plan.forced_mode.has_value() || new_goals || lost_some ||
                              plan.agents_or_policies_changed || (something_unassigned && !plan.goals.removed.empty());
  if (reorganize_now) {
    // The goals and the current assignments are lent to the problem, not copied.
    ReorgProblem problem;
    problem.org = org_.get();
    problem.agents = available_agents();
    problem.goals = std::move(active_);
    problem.current = std::move(assignments_);
    // A recovery rebalances in the on_change mode: a full reorganization on every capability
    // improvement would hand every goal to whichever agent's sensor scores a little higher.
    problem.mode = plan.forced_mode.value_or(org_->policies.reorganization.on_change);
    problem.rebalance = rebalance;
    auto result = reorganize(problem);
    active_ = std::move(problem.goals);
    std::vector<Assignment> before = std::move(problem.current);
    report.reorganized = true;
    report.mode = problem.mode == ReorgMode::kFull ? StepMode::kFull : StepMode::kPartial;
    if (!result) {
      report.notices.push_back({"reorganized", "escalate", "reorganization failed: " + result.error().message});
      assignments_ = std::move(before);
      refresh_potentials(report);
    } else {
      report.gap = result->gap;
      report.rebalanced = result->rebalanced;
      std::vector<Assignment>& now = result->assignments;
      if (!std::is_sorted(before.begin(), before.end(), by_goal)) std::sort(before.begin(), before.end(), by_goal);
      if (!std::is_sorted(now.begin(), now.end(), by_goal)) std::sort(now.begin(), now.end(), by_goal);
      // One pass over both, in goal order: new, moved and ended assignments.
      std::size_t i = 0;
      for (const auto& a : now) {
        while (i < before.size() && before[i].goal < a.goal) report.withdrawn.push_back(before[i++]);
        const bool had_one = i < before.size() && before[i].goal == a.goal;
        if (!had_one || before[i].agent != a.agent || before[i].role != a.role) {
          report.added.push_back(a);
          if (had_one) report.withdrawn.push_back(before[i]);
          potential_when_assigned_[a.goal] = a.potential;
        } else if (before[i].potential != a.potential) {
          report.updated.push_back(a);  // the reorganizer returns current potentials
        }
        if (had_one) ++i;
      }
      while (i < before.size()) report.withdrawn.push_back(before[i++]);
      assignments_ = std::move(now);
    }
  } else if (plan.potentials_stale) {
    refresh_potentials(report);
  }
  std::sort(report.withdrawn.begin(), report.withdrawn.end());
  for (GoalId id : plan.goals.removed) potential_when_assigned_.erase(id);

  // 3. Report what nobody can pursue; escalate only what is newly so.
  report.unassignable = unassignable();
  report.oaf = oaf();
  if (!report.unassignable.empty()) {
    std::set<GoalId> withdrawn_goals;
    for (const auto& a : report.withdrawn) withdrawn_goals.insert(a.goal);
    for (GoalId id : report.unassignable) {
      const bool was_assigned_or_new =
          withdrawn_goals.contains(id) ||
          std::find(plan.goals.added.begin(), plan.goals.added.end(), id) != plan.goals.added.end();
      if (was_assigned_or_new) {
        const GoalInstance* g = tree_->find(id);
        notify(report, "unassignable", fmt::format("goal {} {}({}) cannot be pursued by any live agent", id, g->cls, to_string(g->params)));
      }
    }
  }
  if (report.reorganized && (!report.added.empty() || !report.withdrawn.empty())) {
    notify(report, "reorganized",
           report.rebalanced == 0
               ? fmt::format("{} reorganization: {} assigned, {} withdrawn", to_string(report.mode),
                             report.added.size(), report.withdrawn.size())
               : fmt::format("{} reorganization: {} assigned, {} withdrawn ({} moved to balance the workload)",
                             to_string(report.mode), report.added.size(), report.withdrawn.size(),
                             report.rebalanced));
  }
  return report;
}

std::vector<GoalInstance> ControlComponent::forget_final(std::span<const GoalId> ids) {
  CADRE_EXPECTS(!deferred_);
  std::vector<GoalInstance> out;
  // A pinned instance stays: UnpinGoal on it still changes the pins policy (by class and
  // parameters), so it must still be found.
  const auto pinned = [this](GoalId id) { return goal_pins_.contains(id); };
  for (GoalId id : ids) {
    std::vector<GoalInstance> gone = tree_->forget(id, pinned);
    for (GoalInstance& g : gone) {
      potential_when_assigned_.erase(g.id);  // kept for assignments only; a final goal has none
      out.push_back(std::move(g));
    }
  }
#ifndef NDEBUG
  for (const auto& a : assignments_) CADRE_EXPECTS(tree_->find(a.goal) != nullptr);
#endif
  return out;
}

ControlState ControlComponent::state() const {
  CADRE_EXPECTS(!deferred_);  // a batch's plan is not part of the state: flush() first
  ControlState s;
  for (const auto& [id, g] : tree_->instances()) s.goals.push_back(g);
  s.next_goal_id = tree_->next_id();
  for (const auto& [id, rec] : agents_) s.agents.push_back(rec);
  s.assignments = assignments_;
  s.potential_when_assigned = potential_when_assigned_;
  s.goal_pins = goal_pins_;
  s.pins = org_->policies.assignment.pins;
  s.role_restrictions = org_->policies.assignment.role_restrictions;
  return s;
}

Result<ControlComponent> ControlComponent::restore(Organization org, ControlState s) {
  org.policies.assignment.pins = std::move(s.pins);
  org.policies.assignment.role_restrictions = std::move(s.role_restrictions);
  ControlComponent cc{std::move(org)};
  auto tree = GoalTree::restore(cc.org_->goals, std::move(s.goals), s.next_goal_id);
  if (!tree) return std::unexpected(tree.error());
  cc.tree_ = std::make_unique<GoalTree>(std::move(*tree));
  for (auto& rec : s.agents) {
    const AgentId id = rec.agent.id;
    if (!cc.agents_.emplace(id, std::move(rec)).second) {
      return fail(ErrorCode::kInvalidInput, "restore: agent '{}' appears twice", id);
    }
  }
  for (const auto& a : s.assignments) {
    if (!cc.agents_.contains(a.agent) || cc.tree_->find(a.goal) == nullptr) {
      return fail(ErrorCode::kInvalidInput, "restore: assignment of goal {} to '{}' names an unknown goal or agent",
                  a.goal, a.agent);
    }
  }
  cc.assignments_ = std::move(s.assignments);
  std::sort(cc.assignments_.begin(), cc.assignments_.end(), by_goal);
  cc.active_ = cc.active_goals();
  cc.potential_when_assigned_ = std::move(s.potential_when_assigned);
  cc.goal_pins_ = std::move(s.goal_pins);
  return cc;
}

}  // namespace cadre::reorg
