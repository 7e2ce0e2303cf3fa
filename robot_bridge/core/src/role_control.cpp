#include "cadre/bridge/role_control.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "cadre/bridge/roles.hpp"

namespace cadre::bridge {

namespace {
std::chrono::nanoseconds period_of(double rate_hz) {
  const double r = std::isfinite(rate_hz) && rate_hz > 0.0 ? rate_hz : 1.0;
  return std::chrono::nanoseconds{static_cast<std::int64_t>(std::llround(1e9 / r))};
}
}  // namespace

RoleControl::RoleControl(Factory factory, std::size_t max_steps_per_tick)
    : factory_(std::move(factory)), max_steps_(max_steps_per_tick) {}

RoleControl::Factory RoleControl::from_config(const RobotConfig& config, std::string object_prefix) {
  // One id counter for every role instance this factory makes (ObjectIds copies share it).
  return [config, ids = ObjectIds{std::move(object_prefix)}](const reorg::RoleId& role) -> std::optional<Slot> {
    auto rate = config.rate_hz(role);
    if (!rate) return std::nullopt;
    auto b = make_behaviour(role, config, ids);
    if (!b) return std::nullopt;
    return Slot{std::move(b), *rate};
  };
}

bool RoleControl::higher(const Instance& a, const Instance& b) {
  if (a.rate_hz != b.rate_hz) return a.rate_hz > b.rate_hz;
  if (a.order != b.order) return a.order < b.order;
  return a.assignment.goal < b.assignment.goal;
}

std::vector<RoleControl::Instance*> RoleControl::by_priority() {
  std::vector<Instance*> out;
  out.reserve(running_.size());
  for (auto& [goal, inst] : running_) out.push_back(&inst);
  std::sort(out.begin(), out.end(), [](const Instance* a, const Instance* b) { return higher(*a, *b); });
  return out;
}

std::vector<reorg::GoalId> RoleControl::running() const {
  std::vector<const Instance*> v;
  for (const auto& [goal, inst] : running_) v.push_back(&inst);
  std::sort(v.begin(), v.end(), [](const Instance* a, const Instance* b) { return higher(*a, *b); });
  std::vector<reorg::GoalId> out;
  for (const auto* i : v) out.push_back(i->assignment.goal);
  return out;
}

std::optional<RoleStats> RoleControl::stats(reorg::GoalId goal) const {
  auto it = running_.find(goal);
  if (it == running_.end()) return std::nullopt;
  return it->second.stats;
}

AssignmentChanges RoleControl::set_assignments(const std::vector<RoleAssignment>& assignments, TimePoint now) {
  AssignmentChanges changes;
  std::map<reorg::GoalId, const RoleAssignment*> wanted;
  for (const auto& a : assignments) wanted[a.goal] = &a;
  auto same = [](const RoleAssignment& x, const RoleAssignment& y) {
    return x.role == y.role && x.goal_class == y.goal_class && x.params == y.params;
  };

  for (auto it = running_.begin(); it != running_.end();) {
    auto w = wanted.find(it->first);
    if (w != wanted.end() && same(*w->second, it->second.assignment)) {
      ++it;
      continue;
    }
    it->second.behaviour->stop(now);
    changes.stopped.push_back(it->first);
    if (base_owner_ == it->first) base_owner_.reset();
    it = running_.erase(it);
  }
  for (auto it = finished_.begin(); it != finished_.end();) {
    auto w = wanted.find(it->first);
    if (w != wanted.end() && same(*w->second, it->second)) {
      ++it;
    } else {
      it = finished_.erase(it);
    }
  }
  for (const auto& [goal, a] : wanted) {
    if (running_.contains(goal) || finished_.contains(goal)) continue;
    auto slot = factory_(a->role);
    if (!slot || !slot->behaviour) {
      changes.rejected.emplace_back(goal, fmt::format("this robot has no behaviour for role '{}'", a->role));
      continue;
    }
    if (auto ok = slot->behaviour->start(a->params, now); !ok) {
      changes.rejected.emplace_back(goal, fmt::format("role '{}' cannot start goal {}: {}", a->role, goal,
                                                      ok.error().message));
      continue;
    }
    Instance inst;
    inst.assignment = *a;
    inst.behaviour = std::move(slot->behaviour);
    inst.rate_hz = std::isfinite(slot->rate_hz) && slot->rate_hz > 0.0 ? slot->rate_hz : 1.0;
    inst.period = period_of(inst.rate_hz);
    inst.order = next_order_++;
    inst.next_release = now;
    running_.emplace(goal, std::move(inst));
    changes.started.push_back(goal);
  }
  return changes;
}

TickOutput RoleControl::tick(TimePoint now, const Perception& perception) {
  TickOutput out;
  std::size_t steps = 0;
  bool gripper_taken = false;
  bool trace_taken = false;
  std::vector<reorg::GoalId> done;
  for (Instance* inst : by_priority()) {
    if (now < inst->next_release) continue;
    if (max_steps_ > 0 && steps >= max_steps_) {
      ++inst->stats.deferred;
      continue;
    }
    ++steps;
    Perception p = perception;
    p.owns_base = base_owner_ == inst->assignment.goal;
    Actions a = inst->behaviour->step(now, p);
    const reorg::GoalId goal = inst->assignment.goal;
    out.ran.push_back(goal);
    ++inst->stats.steps;
    // Next release: one period after this one; if that is already past, one period from now.
    if (now - inst->next_release >= inst->period) ++inst->stats.overruns;
    inst->next_release += inst->period;
    if (inst->next_release <= now) inst->next_release = now + inst->period;

    inst->velocity = a.velocity;
    inst->velocity_until = now + 2 * inst->period;
    inst->yielded = a.yield_base;
    if (a.gripper && !gripper_taken) {
      out.gripper = a.gripper;
      gripper_taken = true;
    }
    if (a.request_trace && !trace_taken) {
      out.request_trace = true;
      trace_taken = true;
    }
    for (auto& e : a.events) out.events.push_back({goal, std::move(e)});
    for (auto& n : a.notes) out.notes.push_back({goal, std::move(n)});
    for (auto& line : a.log) out.log.emplace_back(goal, std::move(line));
    if (a.outcome == Outcome::kAchieved) out.achieved.push_back({goal, a.reason});
    if (a.outcome == Outcome::kFailed) out.failed.push_back({goal, a.reason});
    if (a.outcome != Outcome::kRunning) done.push_back(goal);
  }
  for (const auto& goal : done) {
    auto it = running_.find(goal);
    it->second.behaviour->stop(now);
    finished_.emplace(goal, std::move(it->second.assignment));
    running_.erase(it);
    if (base_owner_ == goal) base_owner_.reset();
  }
  choose_base_owner(now, out);
  return out;
}

void RoleControl::choose_base_owner(TimePoint now, TickOutput& out) {
  std::vector<Instance*> candidates;
  for (Instance* inst : by_priority()) {
    if (inst->velocity && now <= inst->velocity_until) candidates.push_back(inst);
  }
  if (candidates.empty()) {
    base_owner_.reset();
    return;
  }
  Instance* best = candidates.front();
  Instance* owner = nullptr;
  if (base_owner_) {
    for (Instance* c : candidates) {
      if (c->assignment.goal == *base_owner_) owner = c;
    }
  }
  Instance* chosen = best;
  if (owner != nullptr && owner->rate_hz >= best->rate_hz) {
    chosen = owner;
    if (owner->yielded) {
      // Round-robin among equal priority: the next one after the owner in age order, cyclically.
      std::vector<Instance*> equals;
      for (Instance* c : candidates) {
        if (c->rate_hz == owner->rate_hz) equals.push_back(c);
      }
      auto it = std::find(equals.begin(), equals.end(), owner);
      ++it;
      chosen = it == equals.end() ? equals.front() : *it;
    }
  }
  for (Instance* c : candidates) c->yielded = false;
  base_owner_ = chosen->assignment.goal;
  out.base_owner = base_owner_;
  out.velocity = chosen->velocity;
}

}  // namespace cadre::bridge
