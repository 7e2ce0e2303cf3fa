// robot_bridge/core: camera detections confirmed over frames before a patroller reports them
// (DetectionConfirmer, Patroller), with their uncertainty; each frame placed from the pose at its
// capture (PoseHistory, Perception::frame_pose); the map's obstacles are not suspicious; object ids
// are unique across role instances (ObjectIds through the Role Control Component's factory),
// robots and restarts (ObjectIds::run_prefix).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <numbers>

#include <gtest/gtest.h>

#include "cadre/bridge/detection_confirm.hpp"
#include "cadre/bridge/geometry.hpp"
#include "cadre/bridge/nav_map.hpp"
#include "cadre/bridge/pose_history.hpp"
#include "cadre/bridge/role_control.hpp"
#include "cadre/bridge/robot_config.hpp"
#include "cadre/bridge/roles.hpp"

namespace cadre::bridge {
namespace {

using namespace std::chrono_literals;
using reorg::Params;
using reorg::Value;

const TimePoint kT0{};

// --- DetectionConfirmer ----------------------------------------------------------------------

TEST(DetectionConfirmer, ASingleFrameBlipIsNotConfirmed) {
  DetectionConfirmer c;
  EXPECT_TRUE(c.frame({{4.0, 6.0}}).empty());
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(c.frame({}).empty()) << i;
  EXPECT_EQ(c.tracks(), 0u) << "a track seen in no frame of the window is forgotten";
}

TEST(DetectionConfirmer, ThreeOfFiveFramesConfirmOnceWithMeanAndSpread) {
  DetectionConfirmer c;  // 3 of 5 within 0.5 m
  EXPECT_TRUE(c.frame({{4.1, 6.0}}).empty());
  EXPECT_TRUE(c.frame({}).empty());
  EXPECT_TRUE(c.frame({{3.9, 6.0}}).empty());
  auto got = c.frame({{4.0, 6.3}});
  ASSERT_EQ(got.size(), 1u);
  EXPECT_NEAR(got[0].mean.x(), 4.0, 1e-12);
  EXPECT_NEAR(got[0].mean.y(), 6.1, 1e-12);
  // Distances from the mean: sqrt(0.01 + 0.01) twice and 0.2: rms = sqrt((0.02 + 0.02 + 0.04) / 3).
  EXPECT_NEAR(got[0].spread_m, std::sqrt(0.08 / 3.0), 1e-12);
  EXPECT_NEAR(got[0].max_dev_m, 0.2, 1e-12);
  EXPECT_EQ(got[0].hits, 3);
  EXPECT_EQ(got[0].window, 4);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(c.frame({{4.0, 6.1}}).empty()) << "confirmed once, not at every frame";
}

TEST(DetectionConfirmer, TheUncertaintyIsTheCovarianceOfTheConfirmingPositions) {
  DetectionConfirmer c{ConfirmParams{.window = 4, .min_hits = 4, .gate_m = 1.0}};
  // Spread 0.4 m along x, 0.1 m along y: the major axis is x.
  EXPECT_TRUE(c.frame({{3.8, 6.05}}).empty());
  EXPECT_TRUE(c.frame({{4.2, 5.95}}).empty());
  EXPECT_TRUE(c.frame({{3.8, 5.95}}).empty());
  auto got = c.frame({{4.2, 6.05}});
  ASSERT_EQ(got.size(), 1u);
  EXPECT_NEAR(got[0].mean.x(), 4.0, 1e-12);
  EXPECT_NEAR(got[0].mean.y(), 6.0, 1e-12);
  // Sample covariance (n - 1): x: 4 * 0.04 / 3, y: 4 * 0.0025 / 3, xy: 0.
  EXPECT_NEAR(got[0].covariance(0, 0), 0.16 / 3.0, 1e-12);
  EXPECT_NEAR(got[0].covariance(1, 1), 0.01 / 3.0, 1e-12);
  EXPECT_NEAR(got[0].covariance(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(got[0].sigma_m, std::sqrt(0.16 / 3.0), 1e-12);
  // Along a diagonal: the major axis's variance is the whole spread.
  DetectionConfirmer d{ConfirmParams{.window = 2, .min_hits = 2, .gate_m = 1.0}};
  EXPECT_TRUE(d.frame({{4.1, 6.1}}).empty());
  got = d.frame({{3.9, 5.9}});
  ASSERT_EQ(got.size(), 1u);
  EXPECT_NEAR(got[0].sigma_m, 0.2, 1e-12);  // 0.02 m^2 along x and y and 0.02 between: 0.04 along the diagonal
}

TEST(DetectionConfirmer, TwoOfFiveOrPositionsOutsideTheGateAreNotConfirmed) {
  DetectionConfirmer c;
  EXPECT_TRUE(c.frame({{4.0, 6.0}}).empty());
  EXPECT_TRUE(c.frame({}).empty());
  EXPECT_TRUE(c.frame({}).empty());
  EXPECT_TRUE(c.frame({{4.0, 6.0}}).empty());
  EXPECT_TRUE(c.frame({}).empty());
  EXPECT_TRUE(c.frame({}).empty());
  // Three frames, each 1 m from the last: three tracks of one sighting each.
  DetectionConfirmer far;
  EXPECT_TRUE(far.frame({{4.0, 6.0}}).empty());
  EXPECT_TRUE(far.frame({{5.0, 6.0}}).empty());
  EXPECT_TRUE(far.frame({{6.0, 6.0}}).empty());
  EXPECT_EQ(far.tracks(), 3u);
}

TEST(DetectionConfirmer, TwoObjectsInOneFrameAreTwoTracks) {
  DetectionConfirmer c;
  std::vector<ConfirmedDetection> got;
  for (int i = 0; i < 3; ++i) {
    for (auto& d : c.frame({{4.0, 6.0}, {4.6, 6.0}})) got.push_back(d);
  }
  ASSERT_EQ(got.size(), 2u);
  std::sort(got.begin(), got.end(), [](const auto& a, const auto& b) { return a.mean.x() < b.mean.x(); });
  EXPECT_NEAR(got[0].mean.x(), 4.0, 1e-12);
  EXPECT_NEAR(got[1].mean.x(), 4.6, 1e-12);
}

// --- Patroller: frames -> reports ------------------------------------------------------------

Params patrol_params(const Polygon& area, const std::string& id = "A") {
  return Params{{"area_id", Value{id}}, {"area", Value{to_model(area)}}};
}

// The detection a camera at the pose (mount at the centre) sees of a point.
Detection seen(const Eigen::Vector3d& pose, const Eigen::Vector2d& at, double confidence = 0.9) {
  const Eigen::Vector2d d = at - pose.head<2>();
  return Detection{wrap_angle(std::atan2(d.y(), d.x()) - pose.z()), d.norm(), confidence};
}

struct Reports {
  std::vector<RaisedEvent> identify;
  std::vector<std::string> log;
};

void collect(Reports& r, Actions& a) {
  for (auto& e : a.events) {
    if (e.cls.value() == "identify") r.identify.push_back(std::move(e));
  }
  for (auto& l : a.log) r.log.push_back(std::move(l));
}

Eigen::Vector2d position_of(const RaisedEvent& e) { return from_model(std::get<reorg::Point>(e.params.at("position"))); }
std::string object_of(const RaisedEvent& e) { return std::get<std::string>(e.params.at("object")); }

const Polygon kLab{{0, 0}, {20, 0}, {20, 20}, {0, 20}};
const Eigen::Vector3d kPose{2.0, 6.0, 0.0};  // the robot holds still here, facing +x (no drive in these tests)

TEST(PatrollerFrames, ASingleFrameBlipIsNotReported) {
  Patroller p{PatrollerParams{}, "p1.1"};
  ASSERT_TRUE(p.start(patrol_params(kLab), kT0).has_value());
  Reports r;
  Perception per;
  per.pose = kPose;
  for (std::uint64_t f = 1; f <= 20; ++f) {
    per.camera_frame = f;
    per.detections.clear();
    if (f == 3) per.detections.push_back(seen(kPose, {4.0, 6.0}));
    Actions a = p.step(kT0 + static_cast<int>(f) * 100ms, per);
    collect(r, a);
  }
  EXPECT_TRUE(r.identify.empty());
  EXPECT_TRUE(p.reported().empty());
}

TEST(PatrollerFrames, OneFrameSteppedManyTimesIsOneFrame) {
  // The RCC steps the role faster than the camera: a frame seen at five steps is still one frame.
  Patroller p{PatrollerParams{}, "p1.1"};
  ASSERT_TRUE(p.start(patrol_params(kLab), kT0).has_value());
  Reports r;
  Perception per;
  per.pose = kPose;
  per.camera_frame = 7;
  per.detections = {seen(kPose, {4.0, 6.0})};
  for (int i = 0; i < 5; ++i) {
    Actions a = p.step(kT0 + i * 100ms, per);
    collect(r, a);
  }
  EXPECT_TRUE(r.identify.empty());
  for (std::uint64_t f = 8; f <= 9; ++f) {
    per.camera_frame = f;
    Actions a = p.step(kT0 + static_cast<int>(f) * 100ms, per);
    collect(r, a);
  }
  EXPECT_EQ(r.identify.size(), 1u) << "frames 7, 8 and 9";
}

TEST(PatrollerFrames, ASteadyDetectionIsReportedOnceWithItsUncertainty) {
  Patroller p{PatrollerParams{}, "p1.1"};
  ASSERT_TRUE(p.start(patrol_params(kLab), kT0).has_value());
  Reports r;
  Perception per;
  per.pose = kPose;
  // +-0.1 m of noise around (4, 6), seen at 40 frames (and the robot's 10 Hz steps twice per frame).
  const double noise[] = {0.1, -0.1, 0.05, -0.05, 0.0};
  for (int i = 0; i < 80; ++i) {
    const auto f = static_cast<std::uint64_t>(1 + i / 2);
    per.camera_frame = f;
    const double n = noise[f % 5];
    per.detections = {seen(kPose, {4.0 + n, 6.0 - n})};
    Actions a = p.step(kT0 + i * 100ms, per);
    collect(r, a);
  }
  ASSERT_EQ(r.identify.size(), 1u);
  const Eigen::Vector2d at = position_of(r.identify[0]);
  // The first three frames: noise[1], noise[2], noise[3] -> mean offset (-0.1 + 0.05 - 0.05) / 3.
  EXPECT_NEAR(at.x(), 4.0 - 0.1 / 3, 1e-9);
  EXPECT_NEAR(at.y(), 6.0 + 0.1 / 3, 1e-9);
  ASSERT_EQ(p.reported().size(), 1u);
  const auto logged = std::find_if(r.log.begin(), r.log.end(), [&](const std::string& l) {
    return l.find(object_of(r.identify[0])) != std::string::npos && l.find("sigma") != std::string::npos;
  });
  ASSERT_NE(logged, r.log.end()) << "the report's uncertainty is logged";
  EXPECT_NE(logged->find("seen in 3 of the last 3 frames"), std::string::npos) << *logged;
  // Offsets n = -0.1, 0.05, -0.05 along (1, -1): variance of n 0.00583 (n - 1), twice that along
  // the diagonal: sigma sqrt(0.01167) = 0.108 m; rms distance from the mean 0.088 m.
  EXPECT_NE(logged->find("sigma 0.11 m (rms 0.09"), std::string::npos) << *logged;
}

TEST(PatrollerFrames, AFrameIsPlacedFromThePoseAtItsCaptureNotTheCurrentPose) {
  Patroller p{PatrollerParams{}, "p1.1"};
  ASSERT_TRUE(p.start(patrol_params(kLab), kT0).has_value());
  Reports r;
  Perception per;
  // The robot has turned a quarter since the frames were taken from kPose.
  per.pose = {2.0, 6.0, std::numbers::pi / 2};
  per.frame_pose = kPose;
  for (std::uint64_t f = 1; f <= 3; ++f) {
    per.camera_frame = f;
    per.detections = {seen(kPose, {4.0, 6.0})};
    Actions a = p.step(kT0 + static_cast<int>(f) * 100ms, per);
    collect(r, a);
  }
  ASSERT_EQ(r.identify.size(), 1u);
  EXPECT_NEAR((position_of(r.identify[0]) - Eigen::Vector2d{4.0, 6.0}).norm(), 0.0, 1e-9)
      << "from the current pose it would be at (2, 8)";
}

TEST(PatrollerFrames, AnObjectItReportedIsNotReportedAgainLaterOrNearby) {
  Patroller p{PatrollerParams{}, "p1.1"};
  ASSERT_TRUE(p.start(patrol_params(kLab), kT0).has_value());
  Reports r;
  Perception per;
  per.pose = kPose;
  std::uint64_t f = 0;
  auto frames = [&](int n, const std::vector<Eigen::Vector2d>& objects) {
    for (int i = 0; i < n; ++i) {
      per.camera_frame = ++f;
      per.detections.clear();
      for (const auto& o : objects) per.detections.push_back(seen(kPose, o));
      Actions a = p.step(kT0 + static_cast<int>(f) * 100ms, per);
      collect(r, a);
    }
  };
  frames(5, {{4.0, 6.0}});
  frames(10, {});               // out of sight: the track is forgotten
  frames(5, {{4.8, 6.3}});      // the same thing, 0.85 m off this time (within dedupe_radius 1.5)
  EXPECT_EQ(r.identify.size(), 1u);
  frames(5, {{7.0, 6.0}});      // another one, 3 m away
  ASSERT_EQ(r.identify.size(), 2u);
  EXPECT_NE(object_of(r.identify[0]), object_of(r.identify[1]));
}

TEST(PatrollerFrames, ADetectionOnTheCrateOfTheMapIsNotReported) {
  auto map = parse_nav_map("world: lab\narea: [[0, 0], [20, 0], [20, 20], [0, 20]]\n"
                           "obstacles:\n  - {id: crate, polygon: [[9, 9], [11, 9], [11, 11], [9, 11]]}\n",
                           "lab.yaml");
  ASSERT_TRUE(map.has_value()) << map.error().message;
  NavigationParams nav;
  nav.map = std::make_shared<const NavMap>(std::move(*map));
  Patroller p{PatrollerParams{}, "p1.1", nav};
  ASSERT_TRUE(p.start(patrol_params(kLab), kT0).has_value());
  Reports r;
  Perception per;
  per.pose = {5.0, 10.0, 0.0};
  for (std::uint64_t f = 1; f <= 20; ++f) {
    per.camera_frame = f;
    // The crate's near face, a point 0.3 m in front of it, and a real object at (5, 12.5).
    per.detections = {seen(per.pose, {9.0, 10.0}), seen(per.pose, {8.7, 10.4}), seen(per.pose, {5.0, 12.5})};
    Actions a = p.step(kT0 + static_cast<int>(f) * 100ms, per);
    collect(r, a);
  }
  ASSERT_EQ(r.identify.size(), 1u) << "only the object off the crate (0.3 m off is within the 0.5 m margin)";
  EXPECT_NEAR((position_of(r.identify[0]) - Eigen::Vector2d{5.0, 12.5}).norm(), 0.0, 1e-9);
  const auto crate_notes = std::count_if(r.log.begin(), r.log.end(), [](const std::string& l) {
    return l.find("obstacle 'crate'") != std::string::npos;
  });
  EXPECT_EQ(crate_notes, 1) << "logged once";
}

TEST(PatrollerFrames, TheObstacleMarginInflatesTheMapsObstacles) {
  auto map = parse_nav_map("world: lab\narea: [[0, 0], [20, 0], [20, 20], [0, 20]]\n"
                           "obstacles:\n  - {id: crate, polygon: [[9, 9], [11, 9], [11, 11], [9, 11]]}\n",
                           "lab.yaml");
  ASSERT_TRUE(map.has_value()) << map.error().message;
  NavigationParams nav;
  nav.map = std::make_shared<const NavMap>(std::move(*map));
  auto reported = [&](double margin, const Eigen::Vector2d& at) {
    PatrollerParams params;
    params.obstacle_margin = margin;
    Patroller p{params, "p1.1", nav};
    EXPECT_TRUE(p.start(patrol_params(kLab), kT0).has_value());
    Perception per;
    per.pose = {5.0, 10.0, 0.0};
    std::size_t n = 0;
    for (std::uint64_t f = 1; f <= 5; ++f) {
      per.camera_frame = f;
      per.detections = {seen(per.pose, at)};
      n += p.step(kT0 + static_cast<int>(f) * 100ms, per).events.size();
    }
    return n;
  };
  EXPECT_EQ(reported(0.5, {8.6, 10.0}), 0u) << "0.4 m off the crate, margin 0.5";
  EXPECT_EQ(reported(0.5, {8.4, 10.0}), 1u) << "0.6 m off the crate";
  EXPECT_EQ(reported(0.0, {8.6, 10.0}), 1u) << "no margin";
  EXPECT_EQ(reported(0.0, {9.5, 10.0}), 0u) << "inside the crate";
}

TEST(PatrollerFrames, WithoutFrameNumbersEveryStepIsAFrame) {
  Patroller p{PatrollerParams{}, "p1.1"};
  ASSERT_TRUE(p.start(patrol_params(kLab), kT0).has_value());
  Reports r;
  Perception per;
  per.pose = kPose;
  per.detections = {seen(kPose, {4.0, 6.0})};
  for (int i = 0; i < 2; ++i) {
    Actions a = p.step(kT0 + i * 100ms, per);
    collect(r, a);
  }
  EXPECT_TRUE(r.identify.empty()) << "two steps: two frames, not three";
  Actions a = p.step(kT0 + 200ms, per);
  collect(r, a);
  EXPECT_EQ(r.identify.size(), 1u);
}

// --- object ids ------------------------------------------------------------------------------

TEST(ObjectIds, CopiesShareOneCounter) {
  ObjectIds a{"r1.5"};
  ObjectIds b = a;
  EXPECT_EQ(a.next(), "r1.5-1");
  EXPECT_EQ(b.next(), "r1.5-2");
  EXPECT_EQ(a.next(), "r1.5-3");
  ObjectIds other{"r1.6"};
  EXPECT_EQ(other.next(), "r1.6-1") << "another run's prefix";
}

TEST(ObjectIds, RunPrefixesDifferAcrossRobotsAndRestarts) {
  const std::string a = ObjectIds::run_prefix("patroller-1", 1766000000000);
  EXPECT_EQ(a, "patroller-1.1766000000000");
  EXPECT_NE(a, ObjectIds::run_prefix("patroller-2", 1766000000000)) << "another robot, the same instant";
  EXPECT_NE(a, ObjectIds::run_prefix("patroller-1", 1766000000001)) << "a restart";
  // An id names its robot and run whatever the robot's id holds: "a.1" at 23 is not "a" at 1.23.
  EXPECT_NE(ObjectIds::run_prefix("a.1", 23) + "-1", ObjectIds::run_prefix("a", 1) + "-1");
  std::set<std::string> all;
  for (const char* robot : {"p", "p.1", "p-1", "q"}) {
    for (std::int64_t t : {1, 11, 12}) {
      ObjectIds ids{ObjectIds::run_prefix(robot, t)};
      for (int i = 0; i < 12; ++i) EXPECT_TRUE(all.insert(ids.next()).second) << "reused";
    }
  }
}

TEST(ObjectIds, TwoPatrolGoalsOfOneBridgeNeverReuseAnId) {
  // Two Patroller role instances made by the bridge's factory, each finding one object in its
  // strip (before, each counted from 1: both objects were "<prefix>-1").
  RobotConfig cfg;
  cfg.id = reorg::AgentId{"patroller-1"};
  cfg.patroller = PatrollerParams{};
  RoleControl rcc{RoleControl::from_config(cfg, "patroller-1.1766000000000")};
  const Polygon west{{0, 0}, {5, 0}, {5, 10}, {0, 10}};
  const Polygon east{{5, 0}, {10, 0}, {10, 10}, {5, 10}};
  const reorg::RoleId patroller{"Patroller"};
  const reorg::GoalClassId patrol_area{"PatrolArea"};
  auto changes = rcc.set_assignments({{reorg::GoalId{1}, patroller, patrol_area, patrol_params(west, "A")},
                                      {reorg::GoalId{2}, patroller, patrol_area, patrol_params(east, "B")}},
                                     kT0);
  ASSERT_EQ(changes.started.size(), 2u);
  Perception per;
  per.pose = {0.5, 5.0, 0.0};
  std::vector<std::string> ids;
  std::set<std::uint64_t> goals;
  for (std::uint64_t f = 1; f <= 10; ++f) {
    per.camera_frame = f;
    per.detections = {seen(per.pose, {3.0, 5.5}), seen(per.pose, {7.0, 4.5})};
    TickOutput out = rcc.tick(kT0 + static_cast<int>(f) * 200ms, per);
    for (const auto& e : out.events) {
      if (e.event.cls.value() != "identify") continue;
      ids.push_back(object_of(e.event));
      goals.insert(e.goal.value);
    }
  }
  ASSERT_EQ(ids.size(), 2u);
  EXPECT_EQ(goals.size(), 2u) << "one object in each strip";
  EXPECT_NE(ids[0], ids[1]);
  for (const auto& id : ids) EXPECT_EQ(id.rfind("patroller-1.1766000000000-", 0), 0u) << id;
}

// --- robot file keys ------------------------------------------------------------------------

TEST(PatrollerConfig, ConfirmationKeysHaveDefaultsAndAreChecked) {
  const std::string head =
      "robot: r1\nagent_types: [Patroller]\ndevices:\n  base: {tcp: \"h:1\"}\n  camera: {source: /dev/video0}\n"
      "roles:\n  Patroller: ";
  auto defaults = parse_robot_config(head + "{}\n", "robot.yaml", nullptr);
  ASSERT_TRUE(defaults.has_value()) << defaults.error().message;
  ASSERT_TRUE(defaults->patroller.has_value());
  EXPECT_EQ(defaults->patroller->confirm_frames, 5);
  EXPECT_EQ(defaults->patroller->confirm_hits, 3);
  EXPECT_DOUBLE_EQ(defaults->patroller->confirm_gate, 0.5);
  EXPECT_DOUBLE_EQ(defaults->patroller->obstacle_margin, 0.5);
  auto set = parse_robot_config(head + "{confirm_frames: 8, confirm_hits: 4, confirm_gate: 0.7, obstacle_margin: 0.2}\n",
                                "robot.yaml", nullptr);
  ASSERT_TRUE(set.has_value()) << set.error().message;
  EXPECT_EQ(set->patroller->confirm_frames, 8);
  EXPECT_EQ(set->patroller->confirm_hits, 4);
  EXPECT_DOUBLE_EQ(set->patroller->confirm_gate, 0.7);
  EXPECT_DOUBLE_EQ(set->patroller->obstacle_margin, 0.2);
  auto more = parse_robot_config(head + "{confirm_frames: 2, confirm_hits: 3}\n", "robot.yaml", nullptr);
  ASSERT_FALSE(more.has_value());
  EXPECT_NE(more.error().message.find("confirm_hits <= confirm_frames"), std::string::npos) << more.error().message;
}

// --- PoseHistory ------------------------------------------------------------------------------

TEST(PoseHistory, InterpolatesBetweenTheSamplesAroundATime) {
  PoseHistory h;
  EXPECT_FALSE(h.at(kT0).has_value()) << "empty";
  ASSERT_TRUE(h.record(kT0, {1.0, 2.0, 0.0}));
  ASSERT_TRUE(h.record(kT0 + 100ms, {2.0, 2.0, 0.4}));
  ASSERT_TRUE(h.record(kT0 + 200ms, {2.0, 3.0, 0.8}));
  auto p = h.at(kT0 + 25ms);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR((*p - Eigen::Vector3d{1.25, 2.0, 0.1}).norm(), 0.0, 1e-12);
  p = h.at(kT0 + 150ms);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR((*p - Eigen::Vector3d{2.0, 2.5, 0.6}).norm(), 0.0, 1e-12);
  EXPECT_NEAR((*h.at(kT0 + 100ms) - Eigen::Vector3d{2.0, 2.0, 0.4}).norm(), 0.0, 1e-12) << "a sample's time";
  EXPECT_FALSE(h.at(kT0 + 201ms).has_value()) << "after the newest: not known yet";
  EXPECT_FALSE(h.at(kT0 - 1ms).has_value()) << "before the oldest";
  EXPECT_EQ(*h.newest(), kT0 + 200ms);
}

TEST(PoseHistory, HeadingsInterpolateAlongTheShorterArcAcrossPi) {
  PoseHistory h;
  const double pi = std::numbers::pi;
  ASSERT_TRUE(h.record(kT0, {0.0, 0.0, pi - 0.1}));
  ASSERT_TRUE(h.record(kT0 + 100ms, {0.0, 0.0, -pi + 0.1}));
  const auto p = h.at(kT0 + 25ms);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(wrap_angle(p->z() - (pi - 0.05)), 0.0, 1e-12) << p->z() << ": through pi, not through 0";
}

TEST(PoseHistory, OlderSamplesAreRefusedAndOldOnesForgotten) {
  PoseHistory h{std::chrono::milliseconds{1000}};
  ASSERT_TRUE(h.record(kT0 + 100ms, {1.0, 0.0, 0.0}));
  EXPECT_FALSE(h.record(kT0 + 50ms, {9.0, 0.0, 0.0}));
  for (int i = 2; i <= 40; ++i) ASSERT_TRUE(h.record(kT0 + i * 100ms, {static_cast<double>(i), 0.0, 0.0}));
  EXPECT_LE(h.size(), 11u) << "1 s of samples at 10 Hz";
  EXPECT_FALSE(h.at(kT0 + 100ms).has_value());
  ASSERT_TRUE(h.at(kT0 + 3950ms).has_value());
  EXPECT_NEAR(h.at(kT0 + 3950ms)->x(), 39.5, 1e-12);
}

}  // namespace
}  // namespace cadre::bridge
