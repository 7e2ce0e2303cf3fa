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
  std::optional<ReorgMode> forced_mode;
  std::set<GoalId> orphaned;  // assignments to drop and place again
  std::vector<std::pair<std::string, std::string>> notices;  // (on, text)
};

ControlComponent::ControlComponent(Organization org)
    : org_(std::make_unique<Organization>(std::move(org))),
      tree_(std::make_unique<GoalTree>(org_->goals)) {}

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
  std::set<GoalId> assigned;
  for (const auto& a : assignments_) assigned.insert(a.goal);
  std::vector<GoalId> out;
  for (GoalId id : tree_->active_leaves()) {
    if (!assigned.contains(id)) out.push_back(id);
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
            return p;
          },
          [&](const PinGoal& pin) -> Result<Plan> {
            const GoalInstance* g = tree_->find(pin.goal);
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
            return p;
          },
          [&](const Reorganize& r) -> Result<Plan> {
            p.forced_mode = r.mode;
            return p;
          },
      },
      input);
}

Result<StepReport> ControlComponent::run(Plan plan) {
  StepReport report;
  report.goals = plan.goals;
  for (const auto& [on, text] : plan.notices) notify(report, on, text);

  // 1. Withdraw what can no longer stand: goals that left Active, unavailable agents, orphans.
  const std::vector<GoalId> leaves = tree_->active_leaves();
  const std::set<GoalId> active(leaves.begin(), leaves.end());
  std::vector<Assignment> kept;
  for (const auto& a : assignments_) {
    const auto rec = agents_.find(a.agent);
    const bool agent_ok = rec != agents_.end() && rec->second.available();
    if (active.contains(a.goal) && agent_ok && !plan.orphaned.contains(a.goal)) {
      kept.push_back(a);
    } else {
      report.withdrawn.push_back(a);
    }
  }
  const bool lost_some = kept.size() != assignments_.size();

  // 2. Decide whether and how to reorganize.
  const bool new_goals = !plan.goals.added.empty();
  const bool something_unassigned = kept.size() < active.size();
  const bool reorganize_now = plan.forced_mode.has_value() || new_goals || lost_some ||
                              plan.agents_or_policies_changed || (something_unassigned && !plan.goals.removed.empty());
  assignments_ = kept;
  if (reorganize_now) {
    ReorgProblem problem;
    problem.org = org_.get();
    problem.agents = available_agents();
    problem.goals = active_goals();
    problem.current = assignments_;
    problem.mode = plan.forced_mode.value_or(org_->policies.reorganization.on_change);
    auto result = reorganize(problem);
    report.reorganized = true;
    report.mode = problem.mode;
    if (!result) {
      report.notices.push_back({"reorganized", "escalate", "reorganization failed: " + result.error().message});
    } else {
      std::map<GoalId, Assignment> before;
      for (const auto& a : assignments_) before.emplace(a.goal, a);
      std::set<GoalId> now_assigned;
      for (const auto& a : result->assignments) {
        now_assigned.insert(a.goal);
        auto it = before.find(a.goal);
        if (it == before.end() || it->second.agent != a.agent || it->second.role != a.role) {
          report.added.push_back(a);
          if (it != before.end()) report.withdrawn.push_back(it->second);
          potential_when_assigned_[a.goal] = a.potential;
        }
      }
      for (const auto& [goal, a] : before) {
        if (!now_assigned.contains(goal)) report.withdrawn.push_back(a);
      }
      assignments_ = result->assignments;
    }
  }
  std::sort(report.withdrawn.begin(), report.withdrawn.end());
  std::erase_if(potential_when_assigned_, [&](const auto& kv) { return !active.contains(kv.first); });

  // 3. Report what nobody can pursue; escalate only what is newly so.
  report.unassignable = unassignable();
  report.oaf = oaf();
  for (GoalId id : report.unassignable) {
    const bool was_assigned_or_new =
        std::any_of(report.withdrawn.begin(), report.withdrawn.end(), [&](const Assignment& a) { return a.goal == id; }) ||
        std::find(plan.goals.added.begin(), plan.goals.added.end(), id) != plan.goals.added.end();
    if (was_assigned_or_new) {
      const GoalInstance* g = tree_->find(id);
      notify(report, "unassignable", fmt::format("goal {} {}({}) cannot be pursued by any live agent", id, g->cls, to_string(g->params)));
    }
  }
  if (report.reorganized && (!report.added.empty() || !report.withdrawn.empty())) {
    notify(report, "reorganized",
           fmt::format("{} reorganization: {} assigned, {} withdrawn", to_string(report.mode), report.added.size(),
                       report.withdrawn.size()));
  }
  return report;
}

ControlState ControlComponent::state() const {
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
  cc.potential_when_assigned_ = std::move(s.potential_when_assigned);
  cc.goal_pins_ = std::move(s.goal_pins);
  return cc;
}

}  // namespace cadre::reorg
