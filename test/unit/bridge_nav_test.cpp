// robot_bridge/core navigation: the grid planner on the known map (inflated obstacles, no path,
// coverage skipping obstacles), local avoidance (sonar ranges -> commanded velocities), the
// navigator's recovery (stall -> back off -> replan -> bounded tries -> failure), driving around an
// obstacle that is not on the map with a simulated sonar, and the map keys of the robot file.
// Simulated time only.
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "cadre/bridge/avoidance.hpp"
#include "cadre/bridge/grid_planner.hpp"
#include "cadre/bridge/nav_map.hpp"
#include "cadre/bridge/navigator.hpp"
#include "cadre/bridge/robot_config.hpp"
#include "cadre/bridge/roles.hpp"
#include "cadre/reorg/config/loader.hpp"

namespace cadre::bridge {
namespace {

using namespace std::chrono_literals;

const std::string kSrc = CADRE_SOURCE_DIR;
const TimePoint kT0{};
const Polygon kCrate{{9, 9}, {11, 9}, {11, 11}, {9, 11}};

NavMap lab() {
  auto m = load_nav_map(kSrc + "/config/worlds/ied-lab.yaml");
  EXPECT_TRUE(m.has_value()) << m.error().message;
  return *m;
}

NavMap box_map(double w, double h, std::vector<Polygon> obstacles) {
  NavMap m;
  m.name = "box";
  m.area = {{0, 0}, {w, 0}, {w, h}, {0, h}};
  for (std::size_t i = 0; i < obstacles.size(); ++i) m.obstacles.push_back({fmt::format("o{}", i), obstacles[i]});
  return m;
}

// The least distance from the polyline (sampled every 2 cm) to the obstacle; negative inside.
double clearance(const Path& path, const Polygon& obstacle) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const double len = (path[i + 1] - path[i]).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / 0.02)));
    for (int k = 0; k <= n; ++k) {
      const Eigen::Vector2d q = path[i] + (static_cast<double>(k) / n) * (path[i + 1] - path[i]);
      const double d = contains(obstacle, q) ? -distance_to_boundary(obstacle, q) : distance_to_boundary(obstacle, q);
      best = std::min(best, d);
    }
  }
  return best;
}

void drive(Eigen::Vector3d& pose, const VelocityCommand& c, double dt) {
  pose.x() += c.v * std::cos(pose.z()) * dt;
  pose.y() += c.v * std::sin(pose.z()) * dt;
  pose.z() = wrap_angle(pose.z() + c.w * dt);
}

// A sonar ring that sees polygons: three rays per transducer (axis and +-10 degrees), the
// nearest hit; nothing within 5 m reads 5 m (no echo).
std::vector<std::optional<double>> sonar(const Eigen::Vector3d& pose, const std::vector<Polygon>& things) {
  std::vector<std::optional<double>> out;
  const double c = std::cos(pose.z()), s = std::sin(pose.z());
  for (const SonarPose& sp : kP3atSonars) {
    const Eigen::Vector2d at = pose.head<2>() + Eigen::Vector2d{c * sp.x - s * sp.y, s * sp.x + c * sp.y};
    double best = 5.0;
    for (double off : {-10.0 * kDeg, 0.0, 10.0 * kDeg}) {
      const double a = pose.z() + sp.heading + off;
      const Eigen::Vector2d d{std::cos(a), std::sin(a)};
      for (const auto& poly : things) {
        for (std::size_t i = 0; i < poly.size(); ++i) {
          const Eigen::Vector2d p = poly[i], q = poly[(i + 1) % poly.size()];
          const Eigen::Vector2d e = q - p;
          const double den = d.x() * e.y() - d.y() * e.x();
          if (std::abs(den) < 1e-12) continue;
          const Eigen::Vector2d w = p - at;
          const double t = (w.x() * e.y() - w.y() * e.x()) / den;
          const double u = (w.x() * d.y() - w.y() * d.x()) / den;
          if (t >= 0.0 && u >= 0.0 && u <= 1.0) best = std::min(best, t);
        }
      }
    }
    out.emplace_back(best);
  }
  return out;
}

const reorg::Organization& ied() {
  static const reorg::Organization org = [] {
    auto o = reorg::config::load_organization(kSrc + "/config/organizations/ied.yaml");
    EXPECT_TRUE(o.has_value());
    return *o;
  }();
  return org;
}

// --- GridPlanner ------------------------------------------------------------------------------

TEST(GridPlanner, ThePathBehindTheCrateKeepsTheInflatedFootprintClear) {
  const NavMap map = lab();
  ASSERT_EQ(map.obstacles.size(), 1u);
  NavigationParams nav;
  const GridPlanner planner{map, nav};
  ASSERT_TRUE(planner.has_map());
  EXPECT_GT(planner.blocked_cells(), 0u);
  // From the start row straight through the crate to the point behind it.
  const Eigen::Vector2d from{10.0, 5.0}, to{10.0, 13.0};
  auto p = planner.plan(from, to);
  ASSERT_TRUE(p.has_value()) << p.error().message;
  EXPECT_GT(p->size(), 2u) << "a straight line would cross the crate";
  EXPECT_EQ(p->front(), from);
  EXPECT_EQ(p->back(), to);
  // Cells are 0.1 m: a free cell's centre is >= inflation away, a point in it at most a half diagonal closer.
  EXPECT_GE(clearance(*p, kCrate), nav.inflation() - 0.075);
  EXPECT_LT(path_length(*p), 8.0 + 2.0 * 2.5) << "around a 2 m crate, not around the world";
}

TEST(GridPlanner, AClearSegmentIsKeptStraight) {
  const GridPlanner planner{lab(), NavigationParams{}};
  auto p = planner.plan({1.0, 1.0}, {6.0, 4.0});
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(*p, (Path{{1.0, 1.0}, {6.0, 4.0}}));
}

TEST(GridPlanner, NoPathIsAClearError) {
  // A wall across the whole area.
  const GridPlanner planner{box_map(10, 10, {{{4, -1}, {5, -1}, {5, 11}, {4, 11}}}), NavigationParams{}};
  auto p = planner.plan({1.0, 5.0}, {8.0, 5.0});
  ASSERT_FALSE(p.has_value());
  EXPECT_EQ(p.error().code, ErrorCode::kInfeasible);
  EXPECT_NE(p.error().message.find("no path from (1.00, 5.00) to (8.00, 5.00)"), std::string::npos)
      << p.error().message;
  // A goal deep inside an obstacle.
  const GridPlanner lab_planner{lab(), NavigationParams{}};
  auto inside = lab_planner.plan({1.0, 1.0}, {10.0, 10.0});
  ASSERT_FALSE(inside.has_value());
  EXPECT_NE(inside.error().message.find("inside an obstacle"), std::string::npos) << inside.error().message;
}

TEST(GridPlanner, AGoalInTheInflationBandIsMovedToTheNearestFreeCell) {
  const NavigationParams nav;
  const GridPlanner planner{lab(), nav};
  auto p = planner.plan({5.0, 10.0}, {8.8, 10.0});   // 0.2 m from the crate: inside the 0.45 m band
  ASSERT_TRUE(p.has_value()) << p.error().message;
  EXPECT_LT((p->back() - Eigen::Vector2d{8.8, 10.0}).norm(), 0.4);
  EXPECT_GE(distance_to_boundary(kCrate, p->back()), nav.inflation());
}

TEST(GridPlanner, AStartPushedIntoTheInflationBandLeavesIt) {
  const GridPlanner planner{lab(), NavigationParams{}};
  auto p = planner.plan({8.8, 10.0}, {5.0, 14.0});
  ASSERT_TRUE(p.has_value()) << p.error().message;
  EXPECT_EQ(p->front(), Eigen::Vector2d(8.8, 10.0));
}

TEST(GridPlanner, SensedPointsAreInflatedAndPlannedAround) {
  const NavigationParams nav;
  const GridPlanner planner{box_map(10, 10, {}), nav};
  std::vector<Eigen::Vector2d> sensed;
  for (double y = 4.0; y <= 6.0; y += 0.1) sensed.emplace_back(5.0, y);   // a wall of echoes
  EXPECT_FALSE(planner.segment_free({1.0, 5.0}, {9.0, 5.0}, sensed));
  auto p = planner.plan({1.0, 5.0}, {9.0, 5.0}, sensed);
  ASSERT_TRUE(p.has_value()) << p.error().message;
  for (const auto& s : sensed) EXPECT_GE(distance_to_path(*p, s), nav.inflation() - 0.075);
  // Without the echoes: straight.
  EXPECT_EQ(planner.plan({1.0, 5.0}, {9.0, 5.0})->size(), 2u);
}

TEST(GridPlanner, WithoutAMapEverythingIsStraight) {
  const GridPlanner planner;
  EXPECT_FALSE(planner.has_map());
  EXPECT_EQ(*planner.plan({0, 0}, {3, 4}), (Path{{0, 0}, {3, 4}}));
  const Path c{{0, 0}, {5, 0}, {5, 2}};
  EXPECT_EQ(planner.coverage(c, {0, 0}), c);
}

TEST(GridPlanner, CoverageSkipsObstacleCellsAndStillCoversTheRest) {
  const NavMap map = lab();
  const NavigationParams nav;
  const GridPlanner planner{map, nav};
  const Path raw = coverage_path(map.area, 2.0);
  ASSERT_LT(clearance(raw, kCrate), nav.inflation()) << "the plain lawnmower runs along the crate's edges";
  const Path c = planner.coverage(raw, {1.0, 1.0});
  ASSERT_GT(c.size(), 10u);
  for (const auto& q : c) EXPECT_TRUE(planner.free(q)) << q.transpose();
  EXPECT_GE(clearance(c, kCrate), nav.inflation() - 0.075);
  // Every point farther than inflation + 1 m from the crate is still within a sweep half-width.
  for (double x = 0.05; x < 20.0; x += 0.25) {
    for (double y = 0.05; y < 20.0; y += 0.25) {
      const Eigen::Vector2d q{x, y};
      if (contains(kCrate, q) || distance_to_boundary(kCrate, q) < nav.inflation() + 1.0) continue;
      ASSERT_LE(distance_to_path(c, q), 1.0 + 0.1) << x << "," << y;
    }
  }
}

TEST(GridPlanner, CoverageDetoursAroundAnObstacleAcrossASweepLine) {
  const Polygon box{{4.0, 3.5}, {6.0, 3.5}, {6.0, 6.5}, {4.0, 6.5}};   // the line y = 5 runs through it
  const NavigationParams nav;
  const GridPlanner planner{box_map(10, 10, {box}), nav};
  const Path raw = coverage_path(Polygon{{0, 0}, {10, 0}, {10, 10}, {0, 10}}, 2.0);
  ASSERT_LT(clearance(raw, box), 0.0);
  const Path c = planner.coverage(raw, {0.5, 0.5});
  EXPECT_GE(clearance(c, box), nav.inflation() - 0.075);
  EXPECT_LE(distance_to_path(c, {1.0, 5.0}), 0.01) << "the line's free parts are kept";
  EXPECT_LE(distance_to_path(c, {9.0, 5.0}), 0.01);
}

// --- avoidance --------------------------------------------------------------------------------

RangeSensing front_at(double range_m) {
  RangeSensing r;
  r.sonar_m.assign(16, std::nullopt);
  r.sonar_m[3] = r.sonar_m[4] = range_m;
  return r;
}

TEST(Avoidance, NothingSensedPassesTheCommandThrough) {
  RangeSensing r;
  r.sonar_m.assign(16, 5.0);   // no echo anywhere
  const AvoidResult a = avoid({0.4, 0.1}, r, NavigationParams{});
  EXPECT_EQ(a.command, (VelocityCommand{0.4, 0.1}));
  EXPECT_FALSE(a.stopped);
  EXPECT_FALSE(a.steered);
}

TEST(Avoidance, AnObstacleCloseAheadStopsForwardMotionButNotReversing) {
  const NavigationParams nav;
  const RangeSensing r = front_at(0.25);
  const AvoidResult a = avoid({0.4, 0.2}, r, nav);
  EXPECT_EQ(a.command.v, 0.0);
  EXPECT_EQ(a.command.w, 0.2) << "turning is left as asked";
  EXPECT_TRUE(a.stopped);
  EXPECT_NEAR(a.front_clearance, 0.245 + 0.25 * std::cos(10 * kDeg) - nav.front_extent, 1e-9);
  EXPECT_EQ(avoid({-0.15, 0.0}, r, nav).command.v, -0.15);
}

TEST(Avoidance, SpeedFallsLinearlyInTheSlowBand) {
  const NavigationParams nav;
  const RangeSensing r = front_at(0.75);
  const AvoidResult a = avoid({0.4, 0.0}, r, nav);
  const double f = a.front_clearance;
  ASSERT_GT(f, nav.avoid.stop_distance);
  ASSERT_LT(f, nav.avoid.slow_distance);
  const double expected = 0.4 * (f - nav.avoid.stop_distance) / (nav.avoid.slow_distance - nav.avoid.stop_distance);
  EXPECT_NEAR(a.command.v, std::max(nav.avoid.creep_speed, expected), 1e-9);
  EXPECT_LT(a.command.v, 0.4);
  EXPECT_FALSE(a.stopped);
}

TEST(Avoidance, SteersAwayFromTheNearerSide) {
  const NavigationParams nav;
  RangeSensing left;
  left.sonar_m.assign(16, 5.0);
  left.sonar_m[2] = left.sonar_m[3] = 0.6;   // front-left
  const AvoidResult l = avoid({0.3, 0.0}, left, nav);
  EXPECT_TRUE(l.steered);
  EXPECT_LT(l.command.w, 0.0) << "obstacle on the left: turn right";
  RangeSensing right;
  right.sonar_m.assign(16, 5.0);
  right.sonar_m[4] = right.sonar_m[5] = 0.6;   // front-right
  EXPECT_GT(avoid({0.3, 0.0}, right, nav).command.w, 0.0);
}

TEST(Avoidance, ObstaclesBesideTheCorridorDoNotSlowIt) {
  RangeSensing r;
  r.sonar_m.assign(16, 5.0);
  r.sonar_m[0] = r.sonar_m[7] = 0.3;   // walls at both sides, 0.44 m from the centre line
  EXPECT_EQ(avoid({0.4, 0.0}, r, NavigationParams{}).command.v, 0.4);
}

TEST(Avoidance, BumpersStopMotionTowardsThem) {
  const NavigationParams nav;
  RangeSensing r;
  r.front_bumpers = 0x01;
  EXPECT_EQ(avoid({0.3, 0.0}, r, nav).command.v, 0.0);
  EXPECT_EQ(avoid({-0.1, 0.0}, r, nav).command.v, -0.1);
  RangeSensing rear;
  rear.rear_bumpers = 0x02;
  EXPECT_EQ(avoid({-0.1, 0.0}, rear, nav).command.v, 0.0);
  EXPECT_TRUE(avoid({-0.1, 0.0}, rear, nav).stopped);
  RangeSensing behind;
  behind.sonar_m.assign(16, 5.0);
  behind.sonar_m[11] = behind.sonar_m[12] = 0.1;
  EXPECT_EQ(avoid({-0.15, 0.0}, behind, nav).command.v, 0.0);
}

TEST(Avoidance, DisabledOrTooFarReadingsChangeNothing) {
  NavigationParams nav;
  const RangeSensing r = front_at(4.0);   // beyond max_sonar_range
  EXPECT_EQ(avoid({0.4, 0.0}, r, nav).command.v, 0.4);
  nav.avoid.enabled = false;
  EXPECT_EQ(avoid({0.4, 0.0}, front_at(0.1), nav).command.v, 0.4);
}

// --- Navigator: recovery ----------------------------------------------------------------------

struct NavRun {
  std::vector<NavStep> steps;
  std::vector<std::string> notes;
  NavStatus status = NavStatus::kDriving;
  std::string reason;
  double seconds = 0.0;
};

// Steps at 10 Hz with a fixed pose (the robot cannot move) until the navigator finishes.
NavRun stuck_run(Navigator& nav, const RangeSensing& ranges, double max_s) {
  NavRun run;
  Perception p;
  p.pose = {1.0, 1.0, 0.0};
  p.ranges = ranges;
  for (int i = 0; i * 0.1 <= max_s; ++i) {
    NavStep s = nav.step(kT0 + i * 100ms, p);
    for (const auto& n : s.notes) run.notes.push_back(n);
    run.steps.push_back(s);
    if (s.status != NavStatus::kDriving) {
      run.status = s.status;
      run.reason = s.reason;
      run.seconds = i * 0.1;
      break;
    }
  }
  return run;
}

TEST(Navigator, AStalledRobotBacksOffReplansAndGivesUpAfterBoundedTries) {
  NavigationParams params;
  Navigator nav{params, FollowerParams{}};
  ASSERT_TRUE(nav.go_to({1.0, 1.0}, {8.0, 1.0}, kT0).has_value());
  RangeSensing ranges;
  ranges.stalled = true;   // the SIP's stall flags: the wheels turn no more
  const NavRun run = stuck_run(nav, ranges, 120.0);
  ASSERT_EQ(run.status, NavStatus::kFailed);
  EXPECT_NE(run.reason.find("gave up after 3 recoveries (stalled at (1.00, 1.00))"), std::string::npos) << run.reason;
  EXPECT_EQ(nav.recoveries(), params.recovery.max_tries + 1);
  // The first recovery comes after stall_after_s: backing off, then a replan.
  std::size_t first_backoff = run.steps.size();
  for (std::size_t i = 0; i < run.steps.size(); ++i) {
    if (run.steps[i].velocity.v < 0.0) {
      first_backoff = i;
      break;
    }
  }
  ASSERT_LT(first_backoff, run.steps.size());
  EXPECT_NEAR(static_cast<double>(first_backoff) * 0.1, params.recovery.stall_after_s, 0.11);
  EXPECT_DOUBLE_EQ(run.steps[first_backoff].velocity.v, -params.recovery.backoff_speed);
  ASSERT_GE(run.notes.size(), 2u);
  EXPECT_NE(run.notes[0].find("recovery 1 of 3: stalled"), std::string::npos) << run.notes[0];
  EXPECT_NE(run.notes[1].find("replanned"), std::string::npos) << run.notes[1];
  // Bounded: four rounds of (stall_after + backoff), not forever.
  EXPECT_LT(run.seconds, 4 * (params.recovery.stall_after_s + params.recovery.backoff_s) + 1.0);
  // And done means done: the next step stops.
  Perception p;
  EXPECT_EQ(nav.step(kT0 + 200s, p).velocity, VelocityCommand{});
}

TEST(Navigator, NoProgressWithoutStallFlagsAlsoRecoversThenFails) {
  NavigationParams params;
  Navigator nav{params, FollowerParams{}};
  ASSERT_TRUE(nav.go_to({1.0, 1.0}, {8.0, 1.0}, kT0).has_value());
  const NavRun run = stuck_run(nav, RangeSensing{}, 200.0);
  ASSERT_EQ(run.status, NavStatus::kFailed);
  EXPECT_NE(run.reason.find("no progress"), std::string::npos) << run.reason;
  EXPECT_GE(run.seconds, 4 * params.recovery.stuck_after_s);
}

TEST(Navigator, AnEchoAheadIsPlannedAroundThenRecoveredFrom) {
  NavigationParams params;
  Navigator nav{params, FollowerParams{}};
  ASSERT_TRUE(nav.go_to({1.0, 1.0}, {8.0, 1.0}, kT0).has_value());
  const NavRun run = stuck_run(nav, front_at(0.2), 60.0);
  ASSERT_EQ(run.status, NavStatus::kFailed);
  // The echo is planned around first (the follower turns away, in place: the robot cannot move
  // here), then the recoveries run out.
  EXPECT_NE(run.reason.find("gave up after 3 recoveries"), std::string::npos) << run.reason;
  ASSERT_FALSE(run.notes.empty());
  EXPECT_NE(run.notes.front().find("replanned to (8.00, 1.00) around"), std::string::npos) << run.notes.front();
  EXPECT_GT(nav.replans(), 0);
}

TEST(Navigator, HeldByTheAvoidanceInACorridorItRecoversThenFails) {
  // A corridor too narrow to pass the echo: no replan helps, the avoidance holds the robot.
  NavigationParams params;
  params.map = std::make_shared<const NavMap>(box_map(10, 0.8, {}));
  Navigator nav{params, FollowerParams{}};
  ASSERT_TRUE(nav.go_to({1.0, 0.4}, {8.0, 0.4}, kT0).has_value());
  NavRun run;
  Perception p;
  p.pose = {1.0, 0.4, 0.0};
  p.ranges = front_at(0.2);
  bool stopped_forward = true;
  for (int i = 0; i < 600 && run.status == NavStatus::kDriving; ++i) {
    NavStep s = nav.step(kT0 + i * 100ms, p);
    stopped_forward = stopped_forward && s.velocity.v <= 0.0;
    run.notes.insert(run.notes.end(), s.notes.begin(), s.notes.end());
    run.status = s.status;
    run.reason = s.reason;
  }
  ASSERT_EQ(run.status, NavStatus::kFailed);
  EXPECT_TRUE(stopped_forward) << "never drove into the echo";
  EXPECT_NE(run.reason.find("held by an obstacle"), std::string::npos) << run.reason;
}

TEST(Navigator, AGoalWithNoPathOnTheMapFailsAtOnce) {
  NavigationParams params;
  params.map = std::make_shared<const NavMap>(box_map(10, 10, {{{4, -1}, {5, -1}, {5, 11}, {4, 11}}}));
  Navigator nav{params, FollowerParams{}};
  auto ok = nav.go_to({1.0, 5.0}, {8.0, 5.0}, kT0);
  ASSERT_FALSE(ok.has_value());
  EXPECT_EQ(ok.error().code, ErrorCode::kInfeasible);
  EXPECT_TRUE(nav.done());
}

TEST(Navigator, DrivesAroundAnObstacleThatIsNotOnTheMap) {
  NavigationParams params;
  params.map = std::make_shared<const NavMap>(box_map(12, 8, {}));
  const Polygon unknown{{5.0, 3.2}, {6.0, 3.2}, {6.0, 4.8}, {5.0, 4.8}};
  Navigator nav{params, FollowerParams{}};
  Eigen::Vector3d pose{1.0, 4.0, 0.0};
  ASSERT_TRUE(nav.go_to(pose.head<2>(), {10.0, 4.0}, kT0).has_value());
  double closest = std::numeric_limits<double>::infinity();
  NavStatus status = NavStatus::kDriving;
  int i = 0;
  for (; i < 1200 && status == NavStatus::kDriving; ++i) {
    Perception p;
    p.pose = pose;
    p.ranges.sonar_m = sonar(pose, {unknown});
    const NavStep s = nav.step(kT0 + i * 100ms, p);
    status = s.status;
    drive(pose, s.velocity, 0.1);
    closest = std::min(closest, distance_to_boundary(unknown, pose.head<2>()));
    ASSERT_FALSE(contains(unknown, pose.head<2>()));
  }
  EXPECT_EQ(status, NavStatus::kArrived) << "at " << pose.transpose() << " after " << i * 0.1 << " s";
  EXPECT_LT((pose.head<2>() - Eigen::Vector2d{10.0, 4.0}).norm(), 0.3);
  EXPECT_GT(closest, params.robot_radius) << "the robot's disc never touched the box";
  EXPECT_GT(nav.replans(), 0);
}

TEST(Navigator, APatrolSkipsAStretchItCannotPassInsteadOfFailing) {
  NavigationParams params;
  Navigator nav{params, FollowerParams{}};
  nav.follow(Path{{1.0, 1.0}, {20.0, 1.0}}, {1.0, 1.0}, kT0);
  RangeSensing ranges;
  ranges.stalled = true;
  const NavRun run = stuck_run(nav, ranges, 400.0);
  EXPECT_NE(run.status, NavStatus::kFailed) << run.reason;
  bool skipped = false;
  for (const auto& n : run.notes) skipped = skipped || n.find("skipping") != std::string::npos;
  EXPECT_TRUE(skipped);
}

// --- roles use it ----------------------------------------------------------------------------

TEST(Navigator, TheDefuserCarriesAroundTheCrateToTheSafeZone) {
  // The case: ied-1 from (6, 14) to the safe zone at (18.25, 1.75): the straight line
  // crosses the crate. With the map the carry leg keeps clear of it.
  NavigationParams params;
  params.map = std::make_shared<const NavMap>(lab());
  Navigator nav{params, FollowerParams{.max_speed = 0.25}};
  Eigen::Vector3d pose{6.0, 13.6, -1.0};
  ASSERT_TRUE(nav.go_to(pose.head<2>(), {18.25, 1.75}, kT0).has_value());
  ASSERT_LT(clearance(Path{{6.0, 13.6}, {18.25, 1.75}}, kCrate), 0.0) << "the straight line crosses the crate";
  EXPECT_GE(clearance(nav.path(), kCrate), params.inflation() - 0.075);
  NavStatus status = NavStatus::kDriving;
  double closest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3000 && status == NavStatus::kDriving; ++i) {
    Perception p;
    p.pose = pose;
    p.ranges.sonar_m = sonar(pose, {kCrate});
    const NavStep s = nav.step(kT0 + i * 100ms, p);
    status = s.status;
    drive(pose, s.velocity, 0.1);
    closest = std::min(closest, distance_to_boundary(kCrate, pose.head<2>()));
  }
  EXPECT_EQ(status, NavStatus::kArrived);
  EXPECT_GT(closest, params.robot_radius);
}

TEST(Navigator, TheDefuserRoleTakesIed1ToTheSafeZoneAroundTheCrate) {
  // Issue 13's demo: defuser-1 from its start (5, 1) to ied-1 at (6, 14), then to the lab's safe
  // zone (18.25, 1.75) with the object: the straight carry crosses the crate. A gripper that takes
  // 0.5 s per move and holds an object within 0.5 m of the jaws; the crate seen by the sonar.
  const auto cfg = load_robot_config(kSrc + "/config/robots/defuser.yaml", &ied());
  ASSERT_TRUE(cfg.has_value()) << cfg.error().message;
  ASSERT_TRUE(cfg->defuser && cfg->safe_zone && cfg->navigation.map);
  Defuser d{*cfg->defuser, *cfg->safe_zone, cfg->navigation};
  Eigen::Vector2d object{6.0, 14.0};
  ASSERT_TRUE(d.start(reorg::Params{{"object", reorg::Value{std::string{"ied-1"}}},
                                    {"position", reorg::Value{reorg::Point{object.x(), object.y()}}}},
                      kT0)
                  .has_value());
  Perception per;
  per.pose = {5.0, 1.0, std::numbers::pi / 2};
  GripperPhase g = GripperPhase::kClosed;
  std::optional<std::pair<GripperCommand, TimePoint>> moving;
  Actions a;
  double closest = std::numeric_limits<double>::infinity();
  const double grip = cfg->defuser->grip_distance;
  for (int i = 0; i < 20000 && a.outcome == Outcome::kRunning; ++i) {
    const TimePoint now = kT0 + i * 100ms;
    const Eigen::Vector2d jaws = per.pose.head<2>() + grip * Eigen::Vector2d{std::cos(per.pose.z()), std::sin(per.pose.z())};
    if (moving && now - moving->second >= 500ms) {
      g = moving->first == GripperCommand::kOpen ? GripperPhase::kOpen
          : (jaws - object).norm() < 0.5         ? GripperPhase::kHolding
                                                 : GripperPhase::kClosed;
      moving.reset();
    }
    per.gripper = g;
    per.ranges.sonar_m = sonar(per.pose, {kCrate});
    a = d.step(now, per);
    if (a.gripper) {
      moving = std::pair{*a.gripper, now};
      g = *a.gripper == GripperCommand::kOpen ? GripperPhase::kOpening : GripperPhase::kClosing;
    }
    if (a.velocity) drive(per.pose, *a.velocity, 0.1);
    if (g == GripperPhase::kHolding) object = per.pose.head<2>() + grip * Eigen::Vector2d{std::cos(per.pose.z()), std::sin(per.pose.z())};
    closest = std::min(closest, distance_to_boundary(kCrate, per.pose.head<2>()));
    ASSERT_FALSE(contains(kCrate, per.pose.head<2>()));
  }
  EXPECT_EQ(a.outcome, Outcome::kAchieved) << a.reason;
  EXPECT_LT((object - cfg->safe_zone->center).norm(), cfg->safe_zone->radius) << "ied-1 ends in the safe zone";
  EXPECT_GT(closest, cfg->navigation.robot_radius) << "the defuser's disc never touched the crate";
}

TEST(Navigator, TheIdentifierFailsItsGoalWhenBlockedForGood) {
  IdentifierParams ip;
  ip.approach_timeout_s = 1000.0;
  MachineIdentifier m{ip, NavigationParams{}};
  ASSERT_TRUE(m.start(reorg::Params{{"object", reorg::Value{std::string{"o"}}},
                                    {"position", reorg::Value{reorg::Point{8.0, 1.0}}}},
                      kT0)
                  .has_value());
  Perception p;
  p.pose = {1.0, 1.0, 0.0};
  p.ranges.stalled = true;
  Actions a;
  std::vector<std::string> log;
  for (int i = 0; i < 600 && a.outcome == Outcome::kRunning; ++i) {
    a = m.step(kT0 + i * 100ms, p);
    log.insert(log.end(), a.log.begin(), a.log.end());
  }
  ASSERT_EQ(a.outcome, Outcome::kFailed);
  EXPECT_NE(a.reason.find("cannot reach object o: blocked"), std::string::npos) << a.reason;
  EXPECT_FALSE(log.empty());
}

// --- the robot file and the world file ------------------------------------------------------


TEST(NavMap, ShippedRobotsNameTheLabMap) {
  for (const char* name : {"patroller", "identifier", "defuser"}) {
    auto r = load_robot_config(kSrc + "/config/robots/" + name + ".yaml", &ied());
    ASSERT_TRUE(r.has_value()) << r.error().message;
    ASSERT_NE(r->navigation.map, nullptr) << name;
    EXPECT_EQ(r->navigation.map->name, "ied-lab");
    ASSERT_EQ(r->navigation.map->obstacles.size(), 1u);
    EXPECT_EQ(r->navigation.map->obstacles[0].id, "crate");
  }
}

TEST(NavMap, ObstaclesNotOnTheMapAreSkipped) {
  auto m = parse_nav_map("world: w\narea: [[0, 0], [10, 0], [10, 10], [0, 10]]\nsafe_zone: [[1, 1], [2, 1], [2, 2]]\n"
                         "obstacles:\n  - {id: a, polygon: [[3, 3], [4, 3], [4, 4]]}\n"
                         "  - {id: b, polygon: [[6, 6], [7, 6], [7, 7]], on_map: false}\n",
                         "w.yaml");
  ASSERT_TRUE(m.has_value()) << m.error().message;
  ASSERT_EQ(m->obstacles.size(), 1u);
  EXPECT_EQ(m->obstacles[0].id, "a");
  EXPECT_EQ(m->unknown_obstacles, 1u);
}

TEST(NavMap, ErrorsAreLocated) {
  auto bad = parse_nav_map("world: w\narea: [[0, 0], [10, 0]]\n", "w.yaml");
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("w.yaml:2:7: error:"), std::string::npos) << bad.error().message;
  auto key = parse_nav_map("area: [[0, 0], [10, 0], [10, 10]]\nobstacles:\n  - {id: a, polygn: [[3, 3], [4, 3], [4, 4]]}\n",
                           "w.yaml");
  ASSERT_FALSE(key.has_value());
  EXPECT_NE(key.error().message.find("polygn"), std::string::npos) << key.error().message;
  auto robot = parse_robot_config("robot: r1\nagent_types: [Patroller]\nnavigation: {map: no-such-world.yaml}\n",
                                  kSrc + "/config/robots/r.yaml", &ied());
  ASSERT_FALSE(robot.has_value());
  EXPECT_NE(robot.error().message.find("r.yaml:3:19: error: the map 'no-such-world.yaml' cannot be used"),
            std::string::npos)
      << robot.error().message;
}

TEST(NavMap, NavigationKeysAreRead) {
  auto r = parse_robot_config("robot: r1\nagent_types: [Patroller]\n"
                              "navigation: {robot_radius: 0.35, margin: 0.1, stop_distance: 0.4, max_tries: 5}\n",
                              "r.yaml", &ied());
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_DOUBLE_EQ(r->navigation.inflation(), 0.45);
  EXPECT_DOUBLE_EQ(r->navigation.avoid.stop_distance, 0.4);
  EXPECT_EQ(r->navigation.recovery.max_tries, 5);
  EXPECT_EQ(r->navigation.map, nullptr);
}

}  // namespace
}  // namespace cadre::bridge
