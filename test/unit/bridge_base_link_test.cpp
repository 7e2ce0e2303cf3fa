// robot_bridge/app BaseLink: the world pose across a reconnect whose odometry restarts (as
// AMRISim's does on a new session), sensing from the driver's state, and the link's log lines.
#include <chrono>
#include <numbers>

#include <gtest/gtest.h>

#include "cadre/bridge_app/base_link.hpp"

namespace cadre::bridge_app {
namespace {

using namespace std::chrono_literals;

const arcos::TimePoint kT0 = arcos::TimePoint{} + 100s;

arcos::BaseState connected(std::uint32_t connects, std::uint64_t sips, Eigen::Vector3d odom) {
  arcos::BaseState s;
  s.connected = true;
  s.connects = connects;
  s.sips = sips;
  s.pose = odom;
  s.identity = arcos::RobotIdentity{"AMRISim", "Pioneer", "p3at"};
  return s;
}

TEST(BaseLink, TheFirstConnectionStartsAtTheStartPose) {
  const arcos::Connection c{arcos::ConnectionConfig{}};
  BaseLink link{{2.0, 1.0, std::numbers::pi / 2}};
  auto s = connected(1, 1, {0.0, 0.0, 0.0});
  const auto lines = link.update(s, c, {"connected to AMRISim (Pioneer p3at)"});
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines[0], "base: connected to AMRISim (Pioneer p3at)");
  EXPECT_NE(lines[1].find("handshake done: 'AMRISim' class 'Pioneer' subtype 'p3at'"), std::string::npos);
  s.pose = {1.0, 0.0, 0.0};   // 1 m ahead in odometry = 1 m up in the world
  const Eigen::Vector3d w = link.world_pose(s);
  EXPECT_NEAR(w.x(), 2.0, 1e-9);
  EXPECT_NEAR(w.y(), 2.0, 1e-9);
}

TEST(BaseLink, AReconnectWithRestartedOdometryKeepsTheWorldPose) {
  const arcos::Connection c{arcos::ConnectionConfig{}};
  BaseLink link{{2.0, 1.0, 0.0}};
  auto s = connected(1, 1, {0.0, 0.0, 0.0});
  (void)link.update(s, c, {});
  s.pose = {3.0, 0.5, 0.3};
  s.sips = 50;
  (void)link.update(s, c, {});
  const Eigen::Vector3d before = link.world_pose(s);
  // Lost ...
  s.connected = false;
  s.links_lost = 1;
  s.last_error = "no packet for 2000 ms";
  auto lines = link.update(s, c, {});
  ASSERT_FALSE(lines.empty());
  EXPECT_NE(lines[0].find("link lost (1 so far): no packet for 2000 ms"), std::string::npos) << lines[0];
  // ... and back, the controller's odometry at 0 again.
  s = connected(2, 50, {3.0, 0.5, 0.3});   // no SIP of the new session yet: the old odometry value
  (void)link.update(s, c, {});
  EXPECT_LT((link.world_pose(s) - before).norm(), 1e-9) << "held until the first SIP";
  s.sips = 51;
  s.pose = Eigen::Vector3d::Zero();
  lines = link.update(s, c, {});
  EXPECT_EQ(link.reanchors(), 1);
  EXPECT_LT((link.world_pose(s) - before).norm(), 1e-9) << "no jump back to the start pose";
  // Moving on from there: 1 m ahead in the new odometry is 1 m along the heading it had.
  s.pose = {1.0, 0.0, 0.0};
  const Eigen::Vector3d moved = link.world_pose(s);
  EXPECT_NEAR(moved.x(), before.x() + std::cos(before.z()), 1e-9);
  EXPECT_NEAR(moved.y(), before.y() + std::sin(before.z()), 1e-9);
}

TEST(BaseLink, SensingTakesOnlyFreshReadings) {
  arcos::BaseState s = connected(1, 1, Eigen::Vector3d::Zero());
  s.sonar.resize(16);
  s.sonar[3] = arcos::SonarRange{0.8, kT0};
  s.sonar[4] = arcos::SonarRange{0.9, kT0 - 3s};
  s.front_bumpers = 0x02;
  s.right_stalled = true;
  const bridge::RangeSensing r = BaseLink::sensing(s, kT0 + 100ms, 1.0);
  ASSERT_EQ(r.sonar_m.size(), 16u);
  EXPECT_EQ(r.sonar_m[3], 0.8);
  EXPECT_FALSE(r.sonar_m[4].has_value()) << "3 s old";
  EXPECT_FALSE(r.sonar_m[0].has_value()) << "never read";
  EXPECT_EQ(r.front_bumpers, 0x02);
  EXPECT_TRUE(r.stalled);
  s.connected = false;
  EXPECT_TRUE(BaseLink::sensing(s, kT0, 1.0).sonar_m.empty());
}

}  // namespace
}  // namespace cadre::bridge_app
