// Navigation end to end against the emulator, in one thread with simulated time: cadre-sim's World
// (the lab world, config/worlds/ied-lab.yaml, plus an obstacle that is not on the map or another
// robot in the way) with its emulated P3-AT and sonar ring, the bridge's ARCOS driver over a
// socketpair, BaseLink (pose, sensing) and the Navigator on the lab map. A robot drives from the
// start row to a point behind the crate (9..11, 9..11) and arrives without touching anything. And
// a cut base link: the world pose is kept across the reconnect.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include <gtest/gtest.h>

#include "cadre/arcos/base_driver.hpp"
#include "cadre/arcos/transport.hpp"
#include "cadre/bridge/nav_map.hpp"
#include "cadre/bridge/navigator.hpp"
#include "cadre/bridge/robot_config.hpp"
#include "cadre/bridge/roles.hpp"
#include "cadre/bridge_app/base_link.hpp"
#include "cadre/sim_world/world.hpp"

namespace cadre {
namespace {

using namespace std::chrono_literals;
using sim_world::TimePoint;

const std::string kSrc = CADRE_SOURCE_DIR;
const std::string kLab = kSrc + "/config/worlds/ied-lab.yaml";
const TimePoint kT0 = TimePoint{} + 1000s;
constexpr std::size_t kDefuser = 4;   // defuser-1, starts at (5, 1) facing +y

sim_world::WorldSpec lab_spec() {
  auto spec = sim_world::load_world_file(kLab);
  EXPECT_TRUE(spec.has_value()) << spec.error().message;
  return *spec;
}

double distance_to(const sim_world::Polygon& poly, const Eigen::Vector2d& p) {
  return sim_world::inside(poly, p) ? -sim_world::distance_to_boundary(poly, p) : sim_world::distance_to_boundary(poly, p);
}

class NavRig {
 public:
  NavRig(sim_world::WorldSpec spec, std::size_t robot)
      : world_(std::move(spec), kT0), robot_(robot), link_(world_.spec().robots[robot].start) {
    base_ = std::make_unique<arcos::BaseDriver>(arcos::DriverConfig{}, [this]() -> Result<std::unique_ptr<arcos::Transport>> {
      auto pair = arcos::make_socketpair();
      if (!pair) return std::unexpected(pair.error());
      world_.attach_base(robot_, std::move(pair->a));
      return std::unique_ptr<arcos::Transport>(std::make_unique<arcos::FdTransport>(std::move(pair->b), "socketpair"));
    });
  }

  // One 20 ms tick of the world, the driver and the link.
  void tick() {
    t_ += 20ms;
    world_.step(t_);
    base_->step(t_);
    for (auto& line : link_.update(base_->state(), base_->connection(), base_->take_events())) log_.push_back(line);
    if (world_.blocked(robot_)) ++blocked_ticks_;
  }
  bool connect() {
    (void)base_->connect(t_);
    for (int i = 0; i < 250; ++i) {
      tick();
      if (base_->state().connected && base_->state().sips > 0) return true;
    }
    return false;
  }
  bridge::Perception perception(const bridge::NavigationParams& nav) const {
    bridge::Perception p;
    p.pose = link_.world_pose(base_->state());
    p.ranges = bridge_app::BaseLink::sensing(base_->state(), t_, nav.avoid.sonar_max_age_s);
    return p;
  }
  // Drives with the navigator at 10 Hz until it finishes or `limit` passes; returns its status.
  bridge::NavStatus drive(bridge::Navigator& nav, std::chrono::seconds limit, const sim_world::Polygon* watch) {
    const TimePoint end = t_ + limit;
    bridge::NavStatus status = bridge::NavStatus::kDriving;
    while (t_ < end && status == bridge::NavStatus::kDriving) {
      const bridge::NavStep s = nav.step(t_, perception(nav.params()));
      for (const auto& n : s.notes) log_.push_back(n);
      status = s.status;
      if (status == bridge::NavStatus::kFailed) log_.push_back("failed: " + s.reason);
      base_->set_velocity(s.velocity.v, s.velocity.w, t_);
      for (int i = 0; i < 5; ++i) {
        tick();
        const Eigen::Vector2d at = world_.true_pose(robot_).head<2>();
        if (watch != nullptr) closest_ = std::min(closest_, distance_to(*watch, at));
        closest_crate_ = std::min(closest_crate_, distance_to(world_.spec().obstacles[0].polygon, at));
      }
    }
    base_->set_velocity(0.0, 0.0, t_);
    for (int i = 0; i < 10; ++i) tick();
    return status;
  }
  std::string log() const {
    std::string s;
    for (const auto& l : log_) s += l + "\n";
    return s;
  }

  sim_world::World world_;
  std::size_t robot_;
  bridge_app::BaseLink link_;
  std::unique_ptr<arcos::BaseDriver> base_;
  std::vector<std::string> log_;
  TimePoint t_ = kT0;
  int blocked_ticks_ = 0;
  double closest_ = std::numeric_limits<double>::infinity();
  double closest_crate_ = std::numeric_limits<double>::infinity();
};

bridge::NavigationParams lab_navigation() {
  auto map = bridge::load_nav_map(kLab);
  EXPECT_TRUE(map.has_value());
  bridge::NavigationParams nav;
  nav.map = std::make_shared<const bridge::NavMap>(std::move(*map));
  return nav;
}

TEST(NavigationInSim, DrivesBehindTheCrateAroundAnObstacleThatIsNotOnTheMap) {
  auto spec = lab_spec();
  // On the straight way from (5, 1) to behind the crate, not on the robots' map.
  const sim_world::Polygon box{{6.0, 4.3}, {7.4, 4.3}, {7.4, 5.5}, {6.0, 5.5}};
  spec.obstacles.push_back({"unknown-box", box, false});
  NavRig rig(std::move(spec), kDefuser);
  ASSERT_TRUE(rig.connect()) << rig.log();
  const bridge::NavigationParams params = lab_navigation();
  ASSERT_EQ(params.map->obstacles.size(), 1u) << "the box is not on the map";
  bridge::Navigator nav{params, bridge::FollowerParams{.max_speed = 0.4}};
  const Eigen::Vector2d goal{10.0, 12.5};
  ASSERT_TRUE(nav.go_to(rig.perception(params).pose.head<2>(), goal, rig.t_).has_value());
  const bridge::NavStatus status = rig.drive(nav, 300s, &box);
  ASSERT_EQ(status, bridge::NavStatus::kArrived) << rig.log();
  const Eigen::Vector2d at = rig.world_.true_pose(kDefuser).head<2>();
  EXPECT_LT((at - goal).norm(), 0.4) << at.transpose() << "\n" << rig.log();
  EXPECT_EQ(rig.blocked_ticks_, 0) << "the robot ran into something\n" << rig.log();
  EXPECT_GT(rig.closest_, rig.world_.spec().robot_radius_m) << rig.log();
  EXPECT_GT(rig.closest_crate_, rig.world_.spec().robot_radius_m) << rig.log();
  EXPECT_GT(nav.replans(), 0) << "the box was only known from the sonar\n" << rig.log();
  if (std::getenv("CADRE_NAV_LOG") != nullptr) std::fprintf(stderr, "%s", rig.log().c_str());
}

TEST(NavigationInSim, DrivesAroundAnotherRobotInTheWay) {
  auto spec = lab_spec();
  spec.robots[0].start = {7.0, 6.5, 0.0};   // patroller-1 parked on the way (no client: it stays)
  NavRig rig(std::move(spec), kDefuser);
  ASSERT_TRUE(rig.connect()) << rig.log();
  const bridge::NavigationParams params = lab_navigation();
  bridge::Navigator nav{params, bridge::FollowerParams{.max_speed = 0.4}};
  const Eigen::Vector2d goal{8.0, 12.0};
  ASSERT_TRUE(nav.go_to(rig.perception(params).pose.head<2>(), goal, rig.t_).has_value());
  const bridge::NavStatus status = rig.drive(nav, 300s, nullptr);
  ASSERT_EQ(status, bridge::NavStatus::kArrived) << rig.log();
  EXPECT_LT((rig.world_.true_pose(kDefuser).head<2>() - goal).norm(), 0.4) << rig.log();
  EXPECT_EQ(rig.blocked_ticks_, 0) << "the robots touched\n" << rig.log();
}

TEST(NavigationInSim, TheWorldPoseIsKeptAcrossAReconnect) {
  NavRig rig(lab_spec(), kDefuser);
  ASSERT_TRUE(rig.connect());
  // Drive 1 m ahead.
  for (int i = 0; i < 150; ++i) {
    rig.base_->set_velocity(0.3, 0.0, rig.t_);
    rig.tick();
  }
  rig.base_->set_velocity(0.0, 0.0, rig.t_);
  for (int i = 0; i < 25; ++i) rig.tick();
  const Eigen::Vector3d before = rig.link_.world_pose(rig.base_->state());
  ASSERT_GT(before.y(), 1.5);
  // The link is cut long enough for the driver to give it up, then comes back.
  rig.world_.set_cut(kDefuser, true);
  for (int i = 0; i < 200; ++i) rig.tick();
  EXPECT_FALSE(rig.base_->state().connected);
  rig.world_.set_cut(kDefuser, false);
  for (int i = 0; i < 1000 && rig.link_.reanchors() == 0; ++i) rig.tick();
  ASSERT_EQ(rig.link_.reanchors(), 1) << rig.log();
  const Eigen::Vector3d after = rig.link_.world_pose(rig.base_->state());
  EXPECT_LT((after - before).norm(), 0.02) << before.transpose() << " -> " << after.transpose();
  EXPECT_LT((after.head<2>() - rig.world_.true_pose(kDefuser).head<2>()).norm(), 0.05);
  const std::string log = rig.log();
  EXPECT_NE(log.find("base: link lost"), std::string::npos) << log;
  EXPECT_NE(log.find("base: handshake done"), std::string::npos) << log;
  EXPECT_NE(log.find("base: subtype 'p3at-sh'"), std::string::npos) << log;
  EXPECT_NE(log.find("base: CONFIG:"), std::string::npos) << log;
  EXPECT_NE(log.find("re-anchored"), std::string::npos) << log;
}

// Two robots driving at once, head on along the same line: each sees the other on its sonar,
// plans around it (and recovers if they meet), and both arrive without touching.
TEST(NavigationInSim, TwoRobotsSwapPlacesHeadOn) {
  auto spec = lab_spec();
  spec.robots[3].start = {4.0, 5.0, 0.0};                 // identifier-1
  spec.robots[4].start = {13.0, 5.0, std::numbers::pi};   // defuser-1
  sim_world::World world(std::move(spec), kT0);
  struct Side {
    std::size_t robot;
    Eigen::Vector2d goal;
    std::unique_ptr<arcos::BaseDriver> base;
    std::optional<bridge_app::BaseLink> link;
    std::optional<bridge::Navigator> nav;
    bridge::NavStatus status = bridge::NavStatus::kDriving;
  };
  std::vector<Side> sides(2);
  sides[0].robot = 3, sides[0].goal = {13.0, 5.0};
  sides[1].robot = 4, sides[1].goal = {4.0, 5.0};
  const bridge::NavigationParams params = lab_navigation();
  TimePoint t = kT0;
  std::vector<std::string> log;
  for (auto& s : sides) {
    const std::size_t r = s.robot;
    s.base = std::make_unique<arcos::BaseDriver>(arcos::DriverConfig{}, [&world, r]() -> Result<std::unique_ptr<arcos::Transport>> {
      auto pair = arcos::make_socketpair();
      if (!pair) return std::unexpected(pair.error());
      world.attach_base(r, std::move(pair->a));
      return std::unique_ptr<arcos::Transport>(std::make_unique<arcos::FdTransport>(std::move(pair->b), "socketpair"));
    });
    s.link.emplace(world.spec().robots[r].start);
    s.nav.emplace(params, bridge::FollowerParams{.max_speed = 0.4});
    (void)s.base->connect(t);
  }
  int blocked = 0;
  double closest = std::numeric_limits<double>::infinity();
  auto tick = [&] {
    t += 20ms;
    world.step(t);
    for (auto& s : sides) {
      s.base->step(t);
      for (auto& l : s.link->update(s.base->state(), s.base->connection(), s.base->take_events())) log.push_back(l);
      if (world.blocked(s.robot)) ++blocked;
    }
    closest = std::min(closest, (world.true_pose(3) - world.true_pose(4)).head<2>().norm());
  };
  for (int i = 0; i < 100; ++i) tick();
  for (auto& s : sides) {
    ASSERT_TRUE(s.base->state().connected);
    ASSERT_TRUE(s.nav->go_to(s.link->world_pose(s.base->state()).head<2>(), s.goal, t).has_value());
  }
  for (int step = 0; step < 3000; ++step) {   // 300 s at 10 Hz
    bool all_done = true;
    for (auto& s : sides) {
      if (s.status != bridge::NavStatus::kDriving) {
        s.base->set_velocity(0.0, 0.0, t);
        continue;
      }
      all_done = false;
      bridge::Perception p;
      p.pose = s.link->world_pose(s.base->state());
      p.ranges = bridge_app::BaseLink::sensing(s.base->state(), t, params.avoid.sonar_max_age_s);
      const bridge::NavStep n = s.nav->step(t, p);
      for (const auto& line : n.notes) log.push_back(fmt::format("robot {}: {}", s.robot, line));
      s.status = n.status;
      if (n.status == bridge::NavStatus::kFailed) log.push_back(fmt::format("robot {} failed: {}", s.robot, n.reason));
      s.base->set_velocity(n.velocity.v, n.velocity.w, t);
    }
    if (all_done) break;
    for (int i = 0; i < 5; ++i) tick();
  }
  std::string text;
  for (const auto& l : log) text += l + "\n";
  for (const auto& s : sides) {
    EXPECT_EQ(s.status, bridge::NavStatus::kArrived) << "robot " << s.robot << "\n" << text;
    EXPECT_LT((world.true_pose(s.robot).head<2>() - s.goal).norm(), 0.4) << text;
  }
  EXPECT_GE(closest, 2.0 * world.spec().robot_radius_m) << text;
  EXPECT_EQ(blocked, 0) << text;
}

// The lab's three patrollers, each on its strip of the area (as the AreaDivider makes them), all
// driving at once from the start row: coverage paths that skip the crate, the neighbours seen on
// the sonar, one full pass each without touching the crate or each other.
TEST(NavigationInSim, ThreePatrollersCoverTheirStripsWithoutTouching) {
  auto cfg = bridge::load_robot_config(kSrc + "/config/robots/patroller.yaml");
  ASSERT_TRUE(cfg.has_value()) << cfg.error().message;
  ASSERT_TRUE(cfg->patroller && cfg->navigation.map);
  sim_world::World world(lab_spec(), kT0);
  const auto strips = bridge::divide_vertical(cfg->navigation.map->area, 3);
  struct Patrol {
    std::size_t robot;
    std::unique_ptr<arcos::BaseDriver> base;
    std::optional<bridge_app::BaseLink> link;
    std::unique_ptr<bridge::Patroller> role;
  };
  std::vector<Patrol> team(3);
  TimePoint t = kT0;
  std::vector<std::string> log;
  for (std::size_t k = 0; k < 3; ++k) {
    Patrol& p = team[k];
    p.robot = k;
    p.base = std::make_unique<arcos::BaseDriver>(arcos::DriverConfig{}, [&world, k]() -> Result<std::unique_ptr<arcos::Transport>> {
      auto pair = arcos::make_socketpair();
      if (!pair) return std::unexpected(pair.error());
      world.attach_base(k, std::move(pair->a));
      return std::unique_ptr<arcos::Transport>(std::make_unique<arcos::FdTransport>(std::move(pair->b), "socketpair"));
    });
    p.link.emplace(world.spec().robots[k].start);
    p.role = std::make_unique<bridge::Patroller>(*cfg->patroller, fmt::format("p{}", k), cfg->navigation);
    const reorg::Params goal{{"area_id", reorg::Value{std::string(1, static_cast<char>('A' + k))}},
                             {"area", reorg::Value{bridge::to_model(strips[k])}}};
    ASSERT_TRUE(p.role->start(goal, t).has_value());
    (void)p.base->connect(t);
  }
  int blocked = 0;
  double closest_robots = std::numeric_limits<double>::infinity();
  double closest_crate = std::numeric_limits<double>::infinity();
  const auto& crate = world.spec().obstacles[0].polygon;
  auto tick = [&] {
    t += 20ms;
    world.step(t);
    for (auto& p : team) {
      p.base->step(t);
      (void)p.link->update(p.base->state(), p.base->connection(), p.base->take_events());
      if (world.blocked(p.robot)) ++blocked;
      closest_crate = std::min(closest_crate, distance_to(crate, world.true_pose(p.robot).head<2>()));
    }
    for (std::size_t a = 0; a < 3; ++a) {
      for (std::size_t b = a + 1; b < 3; ++b) {
        closest_robots = std::min(closest_robots, (world.true_pose(a) - world.true_pose(b)).head<2>().norm());
      }
    }
  };
  for (int i = 0; i < 100; ++i) tick();
  for (int step = 0; step < 7000; ++step) {   // 700 s at 10 Hz
    bool all_passed = true;
    for (auto& p : team) {
      bridge::Perception per;
      per.pose = p.link->world_pose(p.base->state());
      per.ranges = bridge_app::BaseLink::sensing(p.base->state(), t, cfg->navigation.avoid.sonar_max_age_s);
      const bridge::Actions a = p.role->step(t, per);
      for (const auto& line : a.log) log.push_back(fmt::format("patroller {}: {}", p.robot + 1, line));
      if (a.velocity) p.base->set_velocity(a.velocity->v, a.velocity->w, t);
      all_passed = all_passed && p.role->passes() >= 1;
    }
    if (all_passed) break;
    for (int i = 0; i < 5; ++i) tick();
  }
  std::string text;
  for (const auto& l : log) text += l + "\n";
  for (const auto& p : team) {
    EXPECT_GE(p.role->passes(), 1) << "patroller " << p.robot + 1 << " at " << world.true_pose(p.robot).transpose()
                                   << "\n" << text;
  }
  EXPECT_EQ(blocked, 0) << text;
  EXPECT_GT(closest_crate, world.spec().robot_radius_m) << text;
  EXPECT_GE(closest_robots, 2.0 * world.spec().robot_radius_m) << text;
  if (std::getenv("CADRE_NAV_LOG") != nullptr) std::fprintf(stderr, "%s", text.c_str());
}

TEST(NavigationInSim, WorldFilesMarkObstaclesThatAreNotOnTheMap) {
  const std::string text =
      "world: w\narea: [[0, 0], [10, 0], [10, 10], [0, 10]]\nsafe_zone: [[1, 1], [2, 1], [2, 2]]\n"
      "obstacles:\n  - {id: a, polygon: [[3, 3], [4, 3], [4, 4]]}\n"
      "  - {id: b, polygon: [[6, 6], [7, 6], [7, 7]], on_map: false}\n"
      "robots:\n  - {id: r, start: [1, 5, 0], devices: [base]}\n";
  auto w = sim_world::parse_world(text, "w.yaml");
  ASSERT_TRUE(w.has_value()) << w.error().message;
  ASSERT_EQ(w->obstacles.size(), 2u);
  EXPECT_TRUE(w->obstacles[0].on_map);
  EXPECT_FALSE(w->obstacles[1].on_map);
  auto m = bridge::parse_nav_map(text, "w.yaml");   // the robots' map of the same file
  ASSERT_TRUE(m.has_value()) << m.error().message;
  EXPECT_EQ(m->obstacles.size(), 1u);
  std::string bad = text;
  bad.replace(bad.find("on_map: false"), 13, "on_map: maybe");
  auto e = sim_world::parse_world(bad, "w.yaml");
  ASSERT_FALSE(e.has_value());
  EXPECT_NE(e.error().message.find("on_map: true or on_map: false"), std::string::npos) << e.error().message;
}

TEST(NavigationInSim, TheEmulatedSonarSeesUnknownObstaclesAndOtherRobots) {
  auto spec = lab_spec();
  spec.obstacles.push_back({"unknown-box", {{4.5, 2.0}, {5.5, 2.0}, {5.5, 2.5}, {4.5, 2.5}}, false});
  NavRig rig(std::move(spec), kDefuser);   // at (5, 1) facing +y; identifier-1 at (4, 1) on its left
  ASSERT_TRUE(rig.connect());
  for (int i = 0; i < 50; ++i) rig.tick();   // the ring is read 4 sonars per SIP
  const bridge::RangeSensing r = bridge_app::BaseLink::sensing(rig.base_->state(), rig.t_, 1.0);
  ASSERT_EQ(r.sonar_m.size(), 16u);
  ASSERT_TRUE(r.sonar_m[3] && r.sonar_m[4]);
  // Front sonars 3 and 4 sit 0.245 m ahead of the centre: the box's face is 1 m ahead.
  EXPECT_NEAR(*r.sonar_m[3], 1.0 - 0.245, 0.03);
  ASSERT_TRUE(r.sonar_m[0].has_value());
  // Sonar 0 looks left (-x in the world) from 0.136 m left of the centre: identifier-1's disc
  // (radius 0.30) is 1 m away centre to centre.
  EXPECT_NEAR(*r.sonar_m[0], 1.0 - 0.136 - 0.30, 0.05);
}

}  // namespace
}  // namespace cadre
