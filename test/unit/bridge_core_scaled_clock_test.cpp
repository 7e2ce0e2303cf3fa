// ScaledClock (robot_bridge/core): the world's time for a bridge whose simulator runs S times faster
// than real time (cadre-bridge --time-scale S). The rules the roles and navigation keep must hold in
// the world's seconds when the bridge's loop steps them by the real clock: each test drives them from
// a real-time loop through the clock and fails when the scale is ignored (the rule then fires S times
// too late in the world).
#include <chrono>

#include <gtest/gtest.h>

#include "cadre/bridge/navigator.hpp"
#include "cadre/bridge/role_control.hpp"
#include "cadre/bridge/scaled_clock.hpp"

namespace cadre::bridge {
namespace {

using namespace std::chrono_literals;

const TimePoint kReal0 = TimePoint{} + 1000s;   // the bridge's start, on the real clock

TEST(ScaledClock, ScaleOneIsTheRealClock) {
  const ScaledClock c{1.0, kReal0};
  EXPECT_EQ(c.at(kReal0 + 1234567ns), kReal0 + 1234567ns);
  EXPECT_EQ(c.at(kReal0 - 5s), kReal0 - 5s);
  EXPECT_DOUBLE_EQ(c.real_seconds(8.0), 8.0);
}

TEST(ScaledClock, ThreeSimulatedSecondsPerRealSecondFromTheOrigin) {
  const ScaledClock c{3.0, kReal0};
  EXPECT_EQ(c.at(kReal0), kReal0);
  EXPECT_EQ(c.at(kReal0 + 1s), kReal0 + 3s);
  EXPECT_EQ(c.at(kReal0 + 20ms), kReal0 + 60ms);
  EXPECT_DOUBLE_EQ(c.real_seconds(3.0), 1.0);
  EXPECT_DOUBLE_EQ(c.simulated_seconds(2.0), 6.0);
  // Exact to the nanosecond after a day of real time.
  EXPECT_EQ(c.at(kReal0 + 24h + 1ns), kReal0 + 72h + 3ns);
  // Monotonic: a later real time is never an earlier simulated one.
  const ScaledClock slow{0.5, kReal0};
  EXPECT_EQ(slow.at(kReal0 + 1s), kReal0 + 500ms);
}

TEST(ScaledClock, AScaleThatIsNotAPositiveNumberIsRefused) {
  for (double bad : {0.0, -3.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    auto c = ScaledClock::make(bad, kReal0);
    ASSERT_FALSE(c.has_value()) << bad;
    EXPECT_EQ(c.error().code, ErrorCode::kInvalidInput);
  }
  ASSERT_TRUE(ScaledClock::make(3.0, kReal0).has_value());
  EXPECT_DOUBLE_EQ(ScaledClock(0.0, kReal0).scale(), 1.0) << "the constructor falls back to real time";
}

// A stalled robot, the navigator stepped every 20 ms of real time (the bridge's loop) with the
// world's time: the first recovery comes after stall_after_s of the world's time, i.e. after
// stall_after_s / 3 real seconds at scale 3, and the back-off lasts backoff_s of the world's time.
TEST(ScaledClock, TheNavigatorsRecoveryTimersHoldInTheWorldsTime) {
  for (double scale : {1.0, 3.0}) {
    SCOPED_TRACE(scale);
    const ScaledClock clock{scale, kReal0};
    NavigationParams params;
    Navigator nav{params, FollowerParams{}};
    ASSERT_TRUE(nav.go_to({1.0, 1.0}, {8.0, 1.0}, clock.at(kReal0)).has_value());
    Perception p;
    p.pose = {1.0, 1.0, 0.0};
    p.ranges.stalled = true;
    std::optional<double> backoff_from, backoff_to;
    for (int i = 1; i < 1000 && !backoff_to; ++i) {
      const TimePoint real = kReal0 + i * 20ms;
      const NavStep s = nav.step(clock.at(real), p);
      const double real_s = i * 0.02;
      if (s.velocity.v < 0.0 && !backoff_from) backoff_from = real_s;
      if (backoff_from && s.velocity.v >= 0.0) backoff_to = real_s;
    }
    ASSERT_TRUE(backoff_from && backoff_to);
    // The watch starts at the first step (20 ms): the recovery within a tick of stall_after_s after it.
    EXPECT_NEAR(*backoff_from - 0.02, params.recovery.stall_after_s / scale, 0.021);
    EXPECT_NEAR(*backoff_to - *backoff_from, params.recovery.backoff_s / scale, 0.041);
  }
}

// A role at 10 Hz, ticked every 20 ms of real time through the clock at scale 3: about 10 steps per
// second of the world's time, 30 per real second (not 10: its period is the world's).
class CountingRole final : public RoleBehaviour {
 public:
  explicit CountingRole(int& steps) : steps_(steps) {}
  Result<void> start(const reorg::Params&, TimePoint) override { return {}; }
  Actions step(TimePoint, const Perception&) override {
    ++steps_;
    return {};
  }
  void stop(TimePoint) override {}

 private:
  int& steps_;
};

TEST(ScaledClock, RolePeriodsHoldInTheWorldsTime) {
  const ScaledClock clock{3.0, kReal0};
  int steps = 0;
  RoleControl rcc{[&](const reorg::RoleId&) -> std::optional<RoleControl::Slot> {
    return RoleControl::Slot{std::make_unique<CountingRole>(steps), 10.0};
  }};
  (void)rcc.set_assignments({{reorg::GoalId{1}, reorg::RoleId{"Patroller"}, reorg::GoalClassId{"PatrolArea"}, {}}},
                            clock.at(kReal0));
  // 2 s of real time = 6 s of the world's: with ticks every 60 ms simulated, a 100 ms period is
  // released every second tick or so (no catch-up bursts): between 50 and 61 steps.
  for (int i = 0; i <= 100; ++i) (void)rcc.tick(clock.at(kReal0 + i * 20ms), Perception{});
  EXPECT_GE(steps, 50);
  EXPECT_LE(steps, 61);
}

}  // namespace
}  // namespace cadre::bridge
