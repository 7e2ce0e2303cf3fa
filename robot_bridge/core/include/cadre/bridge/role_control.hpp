// The Role Control Component (OBAA, paper section 4): runs the roles a robot is assigned, each
// at its own rate, with the paper's "modified rate-monotonic scheduling", starts and stops role
// behaviours as the assignment set changes and merges what they do into one set of commands.
//
//   RoleControl rcc{RoleControl::from_config(robot_config, "patroller-1.3")};
//   auto changes = rcc.set_assignments({{GoalId{7}, RoleId{"Patroller"}, GoalClassId{"PatrolArea"}, params}}, now);
//   TickOutput out = rcc.tick(now, perception);       // call at >= the highest role rate (e.g. 50 Hz)
//   if (out.velocity) base.set_velocity(out.velocity->v, out.velocity->w, now); else base.clear_command(now);
//   for (const GoalEvent& e : out.events) outbox.enqueue(AppEvent{e.event.cls, e.event.params, e.goal}, now);
//
// Scheduling rule (our reading of "modified rate-monotonic"; README has the why):
//  1. Each role instance (one assignment) has the period 1 / rate_hz of its role. Priority is
//     rate-monotonic and static: higher rate first; equal rates by assignment age (older first),
//     then goal id. Deterministic.
//  2. A role is released when its period has elapsed since its last release (first release: when
//     it starts).
//     Each tick runs the released roles in priority order; a step runs to completion (no
//     preemption: steps are short and do no I/O). With max_steps_per_tick > 0, released roles
//     beyond the budget wait, still released, for a later tick (overload starves the lowest
//     priorities first, as in RMS).
//  3. Releases do not pile up: a role that ran late runs once and its next release is one
//     period after it ran (counted as an overrun), never a burst of catch-up steps.
//  4. The modification: priority also arbitrates the shared actuators. The base is driven by
//     the highest-priority role whose latest step issued a velocity command (held valid for two
//     of its periods); among roles of equal priority the current driver keeps the base until it
//     yields (Actions::yield_base, e.g. at the end of a coverage pass), then the next one in
//     age order takes it (round-robin), so two PatrolArea goals on one robot are patrolled in
//     turn. Each role is told whether it drives (Perception::owns_base). Gripper and trace
//     commands go to the highest-priority role issuing one in that tick.
//  5. Events, object notes and outcomes of every role that ran are all passed on, in priority
//     order, with the role's goal id. A role that reports achieved or failed is stopped and not
//     restarted while the same assignment stands.
// Assignment changes: a goal that leaves the set, or whose role or parameters change, is
// stopped (the latter then started afresh); a new one is started. A role this robot has no
// behaviour for, or whose goal parameters are malformed, is rejected (reported, not failed:
// failing a goal is final in GMoDS, and another agent may be able to pursue it).
// Time is injected (`now`); nothing here reads a clock or sleeps. Thread-safety: none.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cadre/bridge/robot_config.hpp"
#include "cadre/bridge/role_behaviour.hpp"
#include "cadre/reorg/ids.hpp"
#include "cadre/reorg/value.hpp"

namespace cadre::bridge {

struct RoleAssignment {
  reorg::GoalId goal;
  reorg::RoleId role;
  reorg::GoalClassId goal_class;
  reorg::Params params;
};

struct AssignmentChanges {
  std::vector<reorg::GoalId> started;
  std::vector<reorg::GoalId> stopped;
  std::vector<std::pair<reorg::GoalId, std::string>> rejected;  // with the reason
};

struct GoalEvent {
  reorg::GoalId goal;  // the goal pursued when it was raised
  RaisedEvent event;
};

struct GoalNote {
  reorg::GoalId goal;
  ObjectNote note;
};

struct GoalOutcome {
  reorg::GoalId goal;
  std::string reason;
};

struct TickOutput {
  std::optional<VelocityCommand> velocity;  // none: no role drives, stop the base
  std::optional<reorg::GoalId> base_owner;
  std::optional<GripperCommand> gripper;
  bool request_trace = false;
  std::vector<GoalEvent> events;
  std::vector<GoalNote> notes;
  std::vector<GoalOutcome> achieved;
  std::vector<GoalOutcome> failed;
  std::vector<reorg::GoalId> ran;           // the roles stepped in this tick, in order
  std::vector<std::pair<reorg::GoalId, std::string>> log;   // the roles' Actions::log lines
};

struct RoleStats {
  std::uint64_t steps = 0;
  std::uint64_t overruns = 0;   // ran more than one period late
  std::uint64_t deferred = 0;   // ticks it waited for the step budget
};

class RoleControl {
 public:
  struct Slot {
    std::unique_ptr<RoleBehaviour> behaviour;
    double rate_hz = 1.0;
  };
  // The behaviour and rate for a role, or nullopt when this robot does not play it.
  using Factory = std::function<std::optional<Slot>(const reorg::RoleId&)>;

  explicit RoleControl(Factory factory, std::size_t max_steps_per_tick = 0);
  // make_behaviour() with the config's rates; object ids "<object_prefix>-<n>" with one counter for
  // every role instance the factory (and its copies) makes.
  [[nodiscard]] static Factory from_config(const RobotConfig& config, std::string object_prefix);

  AssignmentChanges set_assignments(const std::vector<RoleAssignment>& assignments, TimePoint now);
  [[nodiscard]] TickOutput tick(TimePoint now, const Perception& perception);

  // Running role instances, in priority order.
  [[nodiscard]] std::vector<reorg::GoalId> running() const;
  [[nodiscard]] std::optional<RoleStats> stats(reorg::GoalId goal) const;
  [[nodiscard]] std::optional<reorg::GoalId> base_owner() const { return base_owner_; }

 private:
  struct Instance {
    RoleAssignment assignment;
    std::unique_ptr<RoleBehaviour> behaviour;
    double rate_hz = 1.0;
    std::chrono::nanoseconds period{};
    std::uint64_t order = 0;  // start order: older first among equal rates
    TimePoint next_release{};
    std::optional<VelocityCommand> velocity;
    TimePoint velocity_until{};
    bool yielded = false;
    RoleStats stats;
  };

  [[nodiscard]] std::vector<Instance*> by_priority();
  [[nodiscard]] static bool higher(const Instance& a, const Instance& b);
  void choose_base_owner(TimePoint now, TickOutput& out);

  Factory factory_;
  std::size_t max_steps_;
  std::map<reorg::GoalId, Instance> running_;
  std::map<reorg::GoalId, RoleAssignment> finished_;  // achieved or failed, still assigned
  std::uint64_t next_order_ = 0;
  std::optional<reorg::GoalId> base_owner_;
};

}  // namespace cadre::bridge
