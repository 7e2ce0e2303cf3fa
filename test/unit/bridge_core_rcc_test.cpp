// robot_bridge/core Role Control Component: rate-monotonic order and rates, base arbitration,
// round-robin among equals, start/stop on assignment changes, outcomes, budget, overruns.
#include <chrono>
#include <map>
#include <memory>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "cadre/bridge/role_control.hpp"

namespace cadre::bridge {
namespace {

using namespace std::chrono_literals;
using reorg::GoalId;
using reorg::RoleId;

const TimePoint kT0{};

// What the fake behaviours did, shared with the test.
struct Log {
  std::vector<std::pair<GoalId, TimePoint>> steps;
  std::vector<std::string> lifecycle;  // "start G", "stop G"
  std::map<std::uint64_t, bool> owned;  // last owns_base seen per goal
};

struct Script {
  std::optional<VelocityCommand> velocity;
  int achieve_after = 0;   // 0: never
  int yield_every = 0;     // 0: never
};

class FakeRole final : public RoleBehaviour {
 public:
  FakeRole(Log& log, Script script) : log_(log), script_(script) {}
  Result<void> start(const reorg::Params& p, TimePoint) override {
    if (p.contains("bad")) return fail(ErrorCode::kInvalidInput, "bad params");
    goal_ = p.contains("goal") ? GoalId{static_cast<std::uint64_t>(std::get<std::int64_t>(p.at("goal")))} : GoalId{};
    log_.lifecycle.push_back(fmt::format("start {}", goal_.value));
    return {};
  }
  Actions step(TimePoint now, const Perception& per) override {
    ++steps_;
    log_.steps.emplace_back(goal_, now);
    log_.owned[goal_.value] = per.owns_base;
    Actions a;
    a.velocity = script_.velocity;
    if (script_.yield_every > 0 && steps_ % script_.yield_every == 0) a.yield_base = true;
    if (script_.achieve_after > 0 && steps_ >= script_.achieve_after) {
      a.outcome = Outcome::kAchieved;
      a.events.push_back({reorg::EventClassId{"done"}, {}});
    }
    return a;
  }
  void stop(TimePoint) override { log_.lifecycle.push_back(fmt::format("stop {}", goal_.value)); }

 private:
  Log& log_;
  Script script_;
  GoalId goal_;
  int steps_ = 0;
};

// Roles "Fast" (20 Hz), "Mid" (10 Hz), "Slow" (2 Hz); scripts per role name.
struct Fixture {
  Log log;
  std::map<std::string, Script> scripts;
  std::map<std::string, double> rates{{"Fast", 20.0}, {"Mid", 10.0}, {"Slow", 2.0}};
  RoleControl rcc;
  explicit Fixture(std::size_t budget = 0)
      : rcc{[this](const RoleId& r) -> std::optional<RoleControl::Slot> {
              auto it = rates.find(r.value());
              if (it == rates.end()) return std::nullopt;
              return RoleControl::Slot{std::make_unique<FakeRole>(log, scripts[r.value()]), it->second};
            },
            budget} {}
};

RoleAssignment assign(std::uint64_t goal, const std::string& role, std::int64_t tag = 0) {
  reorg::Params p{{"goal", reorg::Value{static_cast<std::int64_t>(goal)}}};
  if (tag != 0) p["tag"] = reorg::Value{tag};
  return {GoalId{goal}, RoleId{role}, reorg::GoalClassId{"G"}, p};
}

std::map<std::uint64_t, int> count_steps(const Log& log) {
  std::map<std::uint64_t, int> n;
  for (const auto& [g, t] : log.steps) ++n[g.value];
  return n;
}

TEST(RoleControl, EachRoleRunsAtItsRate) {
  Fixture f;
  f.rcc.set_assignments({assign(1, "Fast"), assign(2, "Mid"), assign(3, "Slow")}, kT0);
  for (int i = 0; i < 100; ++i) (void)f.rcc.tick(kT0 + i * 10ms, Perception{});  // 1 s at 100 Hz
  const auto n = count_steps(f.log);
  EXPECT_EQ(n.at(1), 20);
  EXPECT_EQ(n.at(2), 10);
  EXPECT_EQ(n.at(3), 2);
}

TEST(RoleControl, ReleasedRolesRunHighestRateFirst) {
  Fixture f;
  f.rcc.set_assignments({assign(3, "Slow"), assign(1, "Mid"), assign(2, "Fast")}, kT0);
  const TickOutput out = f.rcc.tick(kT0, Perception{});
  EXPECT_EQ(out.ran, (std::vector<GoalId>{GoalId{2}, GoalId{1}, GoalId{3}}));
  EXPECT_EQ(f.rcc.running(), (std::vector<GoalId>{GoalId{2}, GoalId{1}, GoalId{3}}));
}

TEST(RoleControl, EqualRatesRunOldestAssignmentFirst) {
  Fixture f;
  f.rcc.set_assignments({assign(9, "Mid")}, kT0);
  f.rcc.set_assignments({assign(9, "Mid"), assign(4, "Mid")}, kT0 + 1ms);
  const TickOutput out = f.rcc.tick(kT0 + 1ms, Perception{});
  EXPECT_EQ(out.ran, (std::vector<GoalId>{GoalId{9}, GoalId{4}}));
}

TEST(RoleControl, AssignmentChangesStartAndStopRoles) {
  Fixture f;
  auto c1 = f.rcc.set_assignments({assign(1, "Fast"), assign(2, "Slow")}, kT0);
  EXPECT_EQ(c1.started, (std::vector<GoalId>{GoalId{1}, GoalId{2}}));
  EXPECT_TRUE(c1.stopped.empty());
  auto c2 = f.rcc.set_assignments({assign(2, "Slow"), assign(3, "Mid")}, kT0 + 1s);
  EXPECT_EQ(c2.stopped, (std::vector<GoalId>{GoalId{1}}));
  EXPECT_EQ(c2.started, (std::vector<GoalId>{GoalId{3}}));
  auto c3 = f.rcc.set_assignments({assign(2, "Slow", 7), assign(3, "Mid")}, kT0 + 2s);  // params changed
  EXPECT_EQ(c3.stopped, (std::vector<GoalId>{GoalId{2}}));
  EXPECT_EQ(c3.started, (std::vector<GoalId>{GoalId{2}}));
  auto c4 = f.rcc.set_assignments({}, kT0 + 3s);
  EXPECT_EQ(c4.stopped, (std::vector<GoalId>{GoalId{2}, GoalId{3}}));
  EXPECT_EQ(f.log.lifecycle, (std::vector<std::string>{"start 1", "start 2", "stop 1", "start 3", "stop 2", "start 2",
                                                       "stop 2", "stop 3"}));
  EXPECT_TRUE(f.rcc.running().empty());
}

TEST(RoleControl, RolesWithoutABehaviourOrWithBadParamsAreRejected) {
  Fixture f;
  RoleAssignment bad = assign(2, "Fast");
  bad.params["bad"] = reorg::Value{true};
  auto c = f.rcc.set_assignments({assign(1, "HumanIdentifier"), bad}, kT0);
  ASSERT_EQ(c.rejected.size(), 2u);
  EXPECT_EQ(c.rejected[0].first, GoalId{1});
  EXPECT_NE(c.rejected[0].second.find("HumanIdentifier"), std::string::npos);
  EXPECT_NE(c.rejected[1].second.find("bad params"), std::string::npos);
  EXPECT_TRUE(f.rcc.running().empty());
}

TEST(RoleControl, TheHighestPriorityRoleThatMovesDrivesTheBase) {
  Fixture f;
  f.scripts["Fast"] = Script{VelocityCommand{0.1, 0.0}};
  f.scripts["Mid"] = Script{VelocityCommand{0.3, 0.2}};
  f.rcc.set_assignments({assign(1, "Mid"), assign(2, "Fast")}, kT0);
  TickOutput out = f.rcc.tick(kT0, Perception{});
  ASSERT_TRUE(out.velocity);
  EXPECT_EQ(*out.velocity, (VelocityCommand{0.1, 0.0}));
  EXPECT_EQ(out.base_owner, GoalId{2});
  out = f.rcc.tick(kT0 + 50ms, Perception{});
  EXPECT_TRUE(f.log.owned.at(2));
  EXPECT_FALSE(f.log.owned.at(1));
}

TEST(RoleControl, ARoleThatStopsMovingHandsTheBaseDown) {
  Fixture f;
  f.scripts["Fast"] = Script{std::nullopt};  // e.g. a divider: no motion
  f.scripts["Slow"] = Script{VelocityCommand{0.2, 0.0}};
  f.rcc.set_assignments({assign(1, "Fast"), assign(2, "Slow")}, kT0);
  TickOutput out = f.rcc.tick(kT0, Perception{});
  EXPECT_EQ(out.base_owner, GoalId{2});
  EXPECT_EQ(*out.velocity, (VelocityCommand{0.2, 0.0}));
}

TEST(RoleControl, NoMovingRoleMeansNoVelocity) {
  Fixture f;
  f.rcc.set_assignments({assign(1, "Fast")}, kT0);
  EXPECT_FALSE(f.rcc.tick(kT0, Perception{}).velocity.has_value());
}

TEST(RoleControl, EqualPriorityRolesTakeTurnsAtYieldPoints) {
  Fixture f;
  f.scripts["Mid"] = Script{VelocityCommand{0.3, 0.0}, 0, 5};  // yields every 5th step (a "pass")
  f.rcc.set_assignments({assign(1, "Mid"), assign(2, "Mid")}, kT0);
  std::vector<std::uint64_t> owners;
  for (int i = 0; i < 30; ++i) {
    TickOutput out = f.rcc.tick(kT0 + i * 100ms, Perception{});
    ASSERT_TRUE(out.base_owner);
    if (owners.empty() || owners.back() != out.base_owner->value) owners.push_back(out.base_owner->value);
  }
  // Goal 1 drives first; each yield (steps 5, 10, ...) passes the base on.
  EXPECT_EQ(owners, (std::vector<std::uint64_t>{1, 2, 1, 2, 1, 2, 1}));
}

TEST(RoleControl, AHigherPriorityRoleTakesTheBaseFromAnOwner) {
  Fixture f;
  f.scripts["Mid"] = Script{VelocityCommand{0.3, 0.0}};
  f.scripts["Fast"] = Script{VelocityCommand{0.0, 0.5}};
  f.rcc.set_assignments({assign(1, "Mid")}, kT0);
  EXPECT_EQ(f.rcc.tick(kT0, Perception{}).base_owner, GoalId{1});
  f.rcc.set_assignments({assign(1, "Mid"), assign(2, "Fast")}, kT0 + 100ms);
  EXPECT_EQ(f.rcc.tick(kT0 + 100ms, Perception{}).base_owner, GoalId{2});
}

TEST(RoleControl, AnAchievedRoleIsReportedStoppedAndNotRestarted) {
  Fixture f;
  f.scripts["Mid"] = Script{std::nullopt, 3};
  f.rcc.set_assignments({assign(5, "Mid")}, kT0);
  std::vector<GoalOutcome> achieved;
  std::vector<GoalEvent> events;
  for (int i = 0; i < 10; ++i) {
    TickOutput out = f.rcc.tick(kT0 + i * 100ms, Perception{});
    achieved.insert(achieved.end(), out.achieved.begin(), out.achieved.end());
    events.insert(events.end(), out.events.begin(), out.events.end());
  }
  ASSERT_EQ(achieved.size(), 1u);
  EXPECT_EQ(achieved[0].goal, GoalId{5});
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].goal, GoalId{5}) << "events carry the goal they were raised from";
  EXPECT_TRUE(f.rcc.running().empty());
  auto same = f.rcc.set_assignments({assign(5, "Mid")}, kT0 + 2s);
  EXPECT_TRUE(same.started.empty()) << "the same assignment does not restart a finished role";
  (void)f.rcc.set_assignments({}, kT0 + 3s);
  auto again = f.rcc.set_assignments({assign(5, "Mid")}, kT0 + 4s);
  EXPECT_EQ(again.started, (std::vector<GoalId>{GoalId{5}}));
}

TEST(RoleControl, OverloadDefersTheLowestPriority) {
  Fixture f{1};  // one step per tick
  f.rcc.set_assignments({assign(1, "Fast"), assign(2, "Slow")}, kT0);
  for (int i = 0; i < 20; ++i) (void)f.rcc.tick(kT0 + i * 50ms, Perception{});  // 20 Hz ticks: Fast always due
  const auto n = count_steps(f.log);
  EXPECT_EQ(n.at(1), 20);
  EXPECT_EQ(n.count(2), 0u);
  EXPECT_GT(f.rcc.stats(GoalId{2})->deferred, 0u);
}

TEST(RoleControl, ALateTickRunsARoleOnceNotInABurst) {
  Fixture f;
  f.rcc.set_assignments({assign(1, "Mid")}, kT0);
  (void)f.rcc.tick(kT0, Perception{});
  (void)f.rcc.tick(kT0 + 1s, Perception{});      // ten periods late
  (void)f.rcc.tick(kT0 + 1s + 1ms, Perception{});
  (void)f.rcc.tick(kT0 + 1s + 100ms, Perception{});
  const auto n = count_steps(f.log);
  EXPECT_EQ(n.at(1), 3);
  EXPECT_EQ(f.rcc.stats(GoalId{1})->overruns, 1u);
}

}  // namespace
}  // namespace cadre::bridge
