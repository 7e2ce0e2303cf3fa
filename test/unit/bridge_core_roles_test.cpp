// robot_bridge/core role behaviours against simulated perception: Patroller, MachineIdentifier,
// Defuser, AreaDivider. Simulated time only.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "cadre/bridge/geometry.hpp"
#include "cadre/bridge/roles.hpp"

namespace cadre::bridge {
namespace {

using namespace std::chrono_literals;
using reorg::Params;
using reorg::Value;

const TimePoint kT0{};

void drive(Eigen::Vector3d& pose, const std::optional<VelocityCommand>& c, double dt) {
  if (!c) return;
  pose.x() += c->v * std::cos(pose.z()) * dt;
  pose.y() += c->v * std::sin(pose.z()) * dt;
  pose.z() = wrap_angle(pose.z() + c->w * dt);
}

Params patrol_params(const Polygon& area) {
  return Params{{"area_id", Value{std::string{"A"}}}, {"area", Value{to_model(area)}}};
}

Params object_params(const std::string& id, Eigen::Vector2d at) {
  return Params{{"object", Value{id}}, {"position", Value{to_model(at)}}};
}

// A camera that sees objects within 6 m and +-0.5 rad of its axis, exactly.
std::vector<Detection> see(const Eigen::Vector3d& pose, const Eigen::Vector3d& mount,
                           const std::vector<Eigen::Vector2d>& objects) {
  std::vector<Detection> out;
  const double c = std::cos(pose.z()), s = std::sin(pose.z());
  const Eigen::Vector2d cam = pose.head<2>() + Eigen::Vector2d{c * mount.x() - s * mount.y(), s * mount.x() + c * mount.y()};
  for (const auto& o : objects) {
    const Eigen::Vector2d d = o - cam;
    const double bearing = wrap_angle(std::atan2(d.y(), d.x()) - pose.z() - mount.z());
    if (d.norm() < 6.0 && std::abs(bearing) < 0.5) out.push_back({bearing, d.norm(), 0.9});
  }
  return out;
}

TEST(DetectionPosition, CombinesPoseMountBearingAndRange) {
  const auto at = detection_position({1.0, 2.0, std::numbers::pi / 2}, {0.2, 0.0, 0.0}, Detection{0.0, 3.0, 1.0});
  EXPECT_NEAR(at.x(), 1.0, 1e-12);
  EXPECT_NEAR(at.y(), 5.2, 1e-12);
  const auto left = detection_position({0, 0, 0}, {0, 0, 0}, Detection{std::numbers::pi / 2, 2.0, 1.0});
  EXPECT_NEAR(left.x(), 0.0, 1e-12);
  EXPECT_NEAR(left.y(), 2.0, 1e-12);
}

struct PatrolRun {
  std::vector<RaisedEvent> identify;
  int yields = 0;
};

PatrolRun patrol(const Polygon& area, const std::vector<Eigen::Vector2d>& objects, std::vector<KnownObject> known,
                 std::vector<TeamMember> team = {}, int max_steps = 6000) {
  PatrollerParams params;
  Patroller p{params, "patroller-1.1"};
  EXPECT_TRUE(p.start(patrol_params(area), kT0).has_value());
  Perception per;
  per.camera_mount = {0.2, 0.0, 0.0};
  per.known_objects = std::move(known);
  per.team = std::move(team);
  PatrolRun run;
  for (int i = 0; i < max_steps && run.yields == 0; ++i) {
    per.detections = see(per.pose, per.camera_mount, objects);
    Actions a = p.step(kT0 + i * 100ms, per);
    for (auto& e : a.events) run.identify.push_back(e);
    if (a.yield_base) ++run.yields;
    drive(per.pose, a.velocity, 0.1);
  }
  return run;
}

const Polygon kArea{{0, 0}, {12, 0}, {12, 8}, {0, 8}};

TEST(Patroller, RaisesIdentifyOncePerObjectWithItsWorldPosition) {
  const Eigen::Vector2d obj1{6.0, 3.0}, obj2{10.5, 7.0};
  const PatrolRun run = patrol(kArea, {obj1, obj2}, {});
  EXPECT_EQ(run.yields, 1) << "one full coverage pass";
  ASSERT_EQ(run.identify.size(), 2u);
  std::vector<Eigen::Vector2d> seen;
  for (const auto& e : run.identify) {
    EXPECT_EQ(e.cls.value(), "identify");
    ASSERT_TRUE(e.params.contains("object"));
    const auto pos = std::get<reorg::Point>(e.params.at("position"));
    seen.push_back(from_model(pos));
  }
  std::sort(seen.begin(), seen.end(), [](auto& a, auto& b) { return a.x() < b.x(); });
  EXPECT_NEAR((seen[0] - obj1).norm(), 0.0, 1e-9);
  EXPECT_NEAR((seen[1] - obj2).norm(), 0.0, 1e-9);
  EXPECT_NE(std::get<std::string>(run.identify[0].params.at("object")),
            std::get<std::string>(run.identify[1].params.at("object")));
  EXPECT_EQ(std::get<std::string>(run.identify[0].params.at("object")).rfind("patroller-1.1-", 0), 0u);
}

TEST(Patroller, AnObjectSomeoneReportedIsNotReportedAgain) {
  const PatrolRun run = patrol(kArea, {{6.0, 3.0}}, {KnownObject{"other-1", {6.3, 3.1}}});
  EXPECT_TRUE(run.identify.empty());
}

// What the camera sees next to a teammate (the IED a defuser carries past, or the robot) is not a
// new object; the same object with the teammate elsewhere is.
TEST(Patroller, WhatATeammateCarriesIsNotReported) {
  TeamMember defuser{reorg::AgentId{"defuser-1"}, {}, Eigen::Vector2d{6.3, 3.2}};
  const PatrolRun carried = patrol(kArea, {{6.0, 3.0}}, {}, {defuser});
  EXPECT_TRUE(carried.identify.empty());
  defuser.position = Eigen::Vector2d{20.0, 20.0};
  const PatrolRun elsewhere = patrol(kArea, {{6.0, 3.0}}, {}, {defuser});
  EXPECT_EQ(elsewhere.identify.size(), 1u);
}

TEST(Patroller, ObjectsOutsideItsAreaAreLeftToTheirPatroller) {
  const PatrolRun run = patrol(kArea, {{13.5, 4.0}}, {});
  EXPECT_TRUE(run.identify.empty());
}

TEST(Patroller, StaysInItsAreaDuringAPass) {
  PatrollerParams params;
  Patroller p{params, "p"};
  ASSERT_TRUE(p.start(patrol_params(kArea), kT0).has_value());
  Perception per;
  per.pose = {0.5, 0.5, 0.0};
  double worst = 0.0;
  for (int i = 0; i < 8000; ++i) {
    Actions a = p.step(kT0 + i * 100ms, per);
    if (a.yield_base) break;
    drive(per.pose, a.velocity, 0.1);
    if (!contains(kArea, per.pose.head<2>())) worst = std::max(worst, distance_to_boundary(kArea, per.pose.head<2>()));
  }
  EXPECT_EQ(p.passes(), 1);
  EXPECT_LT(worst, 0.4) << "the robot may round corners a little, not leave the area";
}

// sim11's strips are 3.3 x 30 m: two lines along the strip, not fifteen across it after a walk
// round its boundary; and a goal taken over mid-patrol starts at the route's nearer end.
TEST(Patroller, ATallStripIsPatrolledAlongItsLengthFromItsNearerEnd) {
  const Polygon strip{{10, 0}, {13.333, 0}, {13.333, 30}, {10, 30}};
  for (const Eigen::Vector2d& start : {Eigen::Vector2d{11.0, 0.5}, Eigen::Vector2d{12.0, 29.5}}) {
    SCOPED_TRACE(start.y());
    Patroller p{PatrollerParams{}, "p"};
    ASSERT_TRUE(p.start(patrol_params(strip), kT0).has_value());
    Perception per;
    per.pose = {start.x(), start.y(), 0.0};
    double driven = 0.0;
    for (int i = 0; i < 20000; ++i) {
      Actions a = p.step(kT0 + i * 100ms, per);
      if (i == 0) {
        EXPECT_LT((p.path().front() - start).norm(), 2.5) << "the route starts near the robot";
      }
      if (a.yield_base) break;
      const Eigen::Vector2d before = per.pose.head<2>();
      drive(per.pose, a.velocity, 0.1);
      driven += (per.pose.head<2>() - before).norm();
    }
    EXPECT_EQ(p.passes(), 1);
    EXPECT_LT(driven, 70.0) << "two 30 m lines and a turn, not 146 m of boundary walk and short lines";
  }
}

TEST(Patroller, RejectsAGoalWithoutAnArea) {
  Patroller p{PatrollerParams{}, "p"};
  auto r = p.start(Params{{"area_id", Value{std::string{"A"}}}}, kT0);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("area"), std::string::npos);
  auto flat = p.start(patrol_params(Polygon{{0, 0}, {1, 1}, {2, 2}}), kT0);
  EXPECT_FALSE(flat.has_value());
}

TEST(Patroller, WithoutRepeatOnePassAchievesTheGoal) {
  PatrollerParams params;
  params.repeat = false;
  Patroller p{params, "p"};
  ASSERT_TRUE(p.start(patrol_params(Polygon{{0, 0}, {4, 0}, {4, 4}, {0, 4}}), kT0).has_value());
  Perception per;
  Outcome last = Outcome::kRunning;
  for (int i = 0; i < 5000 && last == Outcome::kRunning; ++i) {
    Actions a = p.step(kT0 + i * 100ms, per);
    last = a.outcome;
    drive(per.pose, a.velocity, 0.1);
  }
  EXPECT_EQ(last, Outcome::kAchieved);
}

// --- MachineIdentifier -------------------------------------------------------------------

struct Decision {
  Outcome outcome = Outcome::kRunning;
  std::vector<std::string> events;
  std::string note;
};

// The robot stands at the object; readings arrive 200 ms after each request, the list over again
// when it runs out (an inert verdict samples a second side: IdentifierParams::inert_sides).
Decision identify_with(const std::vector<TraceSample>& readings, IdentifierParams params = {}) {
  MachineIdentifier m{params};
  const Eigen::Vector2d obj{3.0, 0.0};
  EXPECT_TRUE(m.start(object_params("o1", obj), kT0).has_value());
  Perception per;
  per.pose = {3.0 - params.standoff, 0.0, 0.0};
  Decision d;
  std::size_t next = 0;
  std::optional<TimePoint> requested;
  for (int i = 0; i < 1000; ++i) {
    const TimePoint now = kT0 + i * 100ms;
    if (requested && now - *requested >= 200ms && !readings.empty()) {
      per.trace = readings[next++ % readings.size()];
      per.trace->stamp = now;
      requested.reset();
    }
    Actions a = m.step(now, per);
    if (a.request_trace) requested = now;
    drive(per.pose, a.velocity, 0.1);
    if (a.outcome != Outcome::kRunning) {
      d.outcome = a.outcome;
      for (const auto& e : a.events) {
        d.events.push_back(e.cls.value());
        EXPECT_EQ(std::get<std::string>(e.params.at("object")), "o1");
        EXPECT_EQ(std::get<reorg::Point>(e.params.at("position")), (reorg::Point{3.0, 0.0}));
      }
      if (!a.notes.empty()) d.note = a.notes.back().status;
      break;
    }
  }
  return d;
}

TraceSample reading(double ppb, double confidence, bool fault = false) { return {ppb, confidence, fault, {}}; }

TEST(MachineIdentifier, ConfidentHighConcentrationRaisesDefuse) {
  auto d = identify_with({reading(500, 0.9), reading(450, 0.8), reading(520, 0.9)});
  EXPECT_EQ(d.outcome, Outcome::kAchieved);
  EXPECT_EQ(d.events, std::vector<std::string>{"defuse"});
  EXPECT_EQ(d.note, "ied");
}

TEST(MachineIdentifier, ConfidentLowConcentrationIsInertAndRaisesNothing) {
  auto d = identify_with({reading(10, 0.9), reading(20, 0.9), reading(5, 0.9)});
  EXPECT_EQ(d.outcome, Outcome::kAchieved);
  EXPECT_TRUE(d.events.empty());
  EXPECT_EQ(d.note, "inert");
}

// A report a few decimetres off can leave the first side out of the detector's reach: background
// there is no verdict until the opposite side has been sampled too.
TEST(MachineIdentifier, BackgroundOnOneSideIsNotInertUntilTheOtherSideIsSampled) {
  const std::vector<TraceSample> first_side_misses{reading(2, 0.95), reading(2, 0.95), reading(2, 0.95),
                                                   reading(600, 0.9), reading(650, 0.9), reading(640, 0.9)};
  auto d = identify_with(first_side_misses);
  EXPECT_EQ(d.outcome, Outcome::kAchieved);
  EXPECT_EQ(d.events, std::vector<std::string>{"defuse"});
  EXPECT_EQ(d.note, "ied");
  IdentifierParams one_side;
  one_side.inert_sides = 1;  // the old rule: the same readings call the IED inert
  EXPECT_EQ(identify_with(first_side_misses, one_side).note, "inert");
}

TEST(MachineIdentifier, TheSecondSideIsOppositeTheFirst) {
  IdentifierParams params;
  MachineIdentifier m{params};
  const Eigen::Vector2d obj{3.0, 0.0};
  ASSERT_TRUE(m.start(object_params("o1", obj), kT0).has_value());
  Perception per;
  per.pose = {3.0 - params.standoff, 0.0, 0.0};   // the first side: west of it
  std::optional<TimePoint> requested;
  bool second = false;
  TimePoint now = kT0;
  for (int i = 0; i < 2000 && !second; ++i, now += 100ms) {
    if (requested && now - *requested >= 200ms) {
      per.trace = reading(2, 0.95);
      per.trace->stamp = now;
      requested.reset();
    }
    Actions a = m.step(now, per);
    ASSERT_EQ(a.outcome, Outcome::kRunning) << a.reason;
    if (a.request_trace) requested = now;
    for (const auto& l : a.log) second = second || l.find("sampling side 2 of 2") != std::string::npos;
    drive(per.pose, a.velocity, 0.1);
  }
  ASSERT_TRUE(second);
  // It then drives to the east side before it samples again.
  for (int i = 0; i < 3000 && m.phase() == MachineIdentifier::Phase::kApproach; ++i, now += 100ms) {
    Actions a = m.step(now, per);
    drive(per.pose, a.velocity, 0.1);
  }
  EXPECT_EQ(m.phase(), MachineIdentifier::Phase::kSampling);
  EXPECT_GT(per.pose.x(), obj.x()) << "sampled at x " << per.pose.x();
  EXPECT_NEAR((per.pose.head<2>() - obj).norm(), params.standoff, params.follower.goal_tolerance + 0.05);
}

TEST(MachineIdentifier, BetweenTheThresholdsIsUncertain) {
  auto d = identify_with({reading(200, 0.9), reading(210, 0.9), reading(190, 0.9)});
  EXPECT_EQ(d.events, std::vector<std::string>{"uncertain"});
}

TEST(MachineIdentifier, HighButUnconfidentIsUncertain) {
  auto d = identify_with({reading(900, 0.3), reading(900, 0.4), reading(900, 0.3)});
  EXPECT_EQ(d.events, std::vector<std::string>{"uncertain"});
}

TEST(MachineIdentifier, ThresholdsAreInclusive) {
  EXPECT_EQ(identify_with({reading(400, 0.6), reading(400, 0.6), reading(400, 0.6)}).events,
            std::vector<std::string>{"defuse"});
  EXPECT_TRUE(identify_with({reading(50, 0.6), reading(50, 0.6), reading(50, 0.6)}).events.empty());
}

TEST(MachineIdentifier, FaultyDetectorIsUncertain) {
  auto d = identify_with({reading(0, 0, true), reading(0, 0, true), reading(0, 0, true)});
  EXPECT_EQ(d.events, std::vector<std::string>{"uncertain"});
}

TEST(MachineIdentifier, NoReadingWithinTheTimeoutIsUncertain) {
  auto d = identify_with({});
  EXPECT_EQ(d.outcome, Outcome::kAchieved);
  EXPECT_EQ(d.events, std::vector<std::string>{"uncertain"});
}

TEST(MachineIdentifier, DrivesToTheStandoffBeforeSampling) {
  IdentifierParams params;
  MachineIdentifier m{params};
  const Eigen::Vector2d obj{6.0, 4.0};
  ASSERT_TRUE(m.start(object_params("o", obj), kT0).has_value());
  Perception per;
  bool requested = false;
  for (int i = 0; i < 3000 && !requested; ++i) {
    Actions a = m.step(kT0 + i * 100ms, per);
    requested = a.request_trace;
    drive(per.pose, a.velocity, 0.1);
  }
  ASSERT_TRUE(requested);
  EXPECT_EQ(m.phase(), MachineIdentifier::Phase::kSampling);
  EXPECT_NEAR((per.pose.head<2>() - obj).norm(), params.standoff, params.follower.goal_tolerance + 0.05);
}

TEST(MachineIdentifier, FailsWhenTheObjectCannotBeReached) {
  IdentifierParams params;
  params.approach_timeout_s = 5.0;
  MachineIdentifier m{params};
  ASSERT_TRUE(m.start(object_params("o", {50.0, 0.0}), kT0).has_value());
  Perception per;  // the robot never moves: its wheels are stuck
  Outcome out = Outcome::kRunning;
  for (int i = 0; i < 200 && out == Outcome::kRunning; ++i) out = m.step(kT0 + i * 100ms, per).outcome;
  EXPECT_EQ(out, Outcome::kFailed);
}

// --- Defuser -----------------------------------------------------------------------------

// A gripper that takes 0.5 s per move and holds the object when it is within 0.5 m of the gripper.
struct SimGripper {
  GripperPhase phase = GripperPhase::kClosed;
  bool moving = false;
  GripperCommand command_kind = GripperCommand::kStop;
  TimePoint since{};
  bool fault_on_close = false;
  void command(GripperCommand c, TimePoint now) {
    moving = true;
    command_kind = c;
    since = now;
    phase = c == GripperCommand::kOpen ? GripperPhase::kOpening : GripperPhase::kClosing;
  }
  void update(TimePoint now, bool object_in_reach) {
    if (!moving || now - since < 500ms) return;
    if (command_kind == GripperCommand::kOpen) phase = GripperPhase::kOpen;
    if (command_kind == GripperCommand::kClose) {
      phase = fault_on_close ? GripperPhase::kFault : object_in_reach ? GripperPhase::kHolding : GripperPhase::kClosed;
    }
    if (command_kind == GripperCommand::kStop) phase = GripperPhase::kIdle;
    moving = false;
  }
};

struct DefuseRun {
  Outcome outcome = Outcome::kRunning;
  std::vector<Defuser::Phase> phases;
  Eigen::Vector2d object;
  std::string reason;
};

DefuseRun defuse(Eigen::Vector2d object, bool fault_on_close = false) {
  DefuserParams params;
  SafeZone zone{{-4.0, -3.0}, 1.5};
  Defuser d{params, zone};
  DefuseRun run;
  run.object = object;
  EXPECT_TRUE(d.start(object_params("o", object), kT0).has_value());
  Perception per;
  SimGripper g;
  g.fault_on_close = fault_on_close;
  for (int i = 0; i < 20000; ++i) {
    const TimePoint now = kT0 + i * 100ms;
    const Eigen::Vector2d grip = per.pose.head<2>() + params.grip_distance * Eigen::Vector2d{std::cos(per.pose.z()), std::sin(per.pose.z())};
    g.update(now, (grip - run.object).norm() < 0.5);
    per.gripper = g.phase;
    Actions a = d.step(now, per);
    if (run.phases.empty() || run.phases.back() != d.phase()) run.phases.push_back(d.phase());
    if (a.gripper) g.command(*a.gripper, now);
    drive(per.pose, a.velocity, 0.1);
    if (g.phase == GripperPhase::kHolding) {
      run.object = per.pose.head<2>() + params.grip_distance * Eigen::Vector2d{std::cos(per.pose.z()), std::sin(per.pose.z())};
    }
    if (a.outcome != Outcome::kRunning) {
      run.outcome = a.outcome;
      run.reason = a.reason;
      break;
    }
  }
  return run;
}

TEST(Defuser, GripsCarriesToTheSafeZoneReleasesAndAchieves) {
  const DefuseRun run = defuse({5.0, 2.0});
  EXPECT_EQ(run.outcome, Outcome::kAchieved) << run.reason;
  using P = Defuser::Phase;
  EXPECT_EQ(run.phases, (std::vector<P>{P::kApproach, P::kOpening, P::kClosing, P::kCarry, P::kReleasing, P::kBackoff,
                                         P::kDone}));
  EXPECT_LT((run.object - Eigen::Vector2d{-4.0, -3.0}).norm(), 1.5) << "the object ends in the safe zone";
}

TEST(Defuser, AGripperFaultFailsTheGoal) {
  const DefuseRun run = defuse({3.0, 0.0}, true);
  EXPECT_EQ(run.outcome, Outcome::kFailed);
  EXPECT_NE(run.reason.find("gripper"), std::string::npos);
}

// Another role of the robot drives the base (RoleControl: owns_base false) and takes the robot
// right to the object: that is no arrival. sim11, 17 Dec: defuser-1's MachineIdentifier drove it
// to object-3 while its Defuser goal for the same object, not driving, took that for its own
// arrival, opened and closed the gripper where it stood and failed the goal ("could not grip").
TEST(Defuser, DoesNotGripWhileAnotherRoleDrivesTheBase) {
  DefuserParams params;
  Defuser d{params, SafeZone{{-4.0, -3.0}, 1.5}};
  const Eigen::Vector2d obj{3.0, 0.0};
  ASSERT_TRUE(d.start(object_params("o", obj), kT0).has_value());
  Perception per;
  per.pose = {obj.x() - params.grip_distance, 0.0, 0.0};   // already where the gripper reaches it
  per.gripper = GripperPhase::kClosed;
  per.owns_base = false;
  for (int i = 0; i < 200; ++i) {
    const Actions a = d.step(kT0 + i * 100ms, per);
    ASSERT_FALSE(a.gripper.has_value()) << "step " << i;
    ASSERT_TRUE(a.velocity.has_value()) << "it claims the base";
    EXPECT_EQ(a.velocity->v, 0.0);
    EXPECT_EQ(a.outcome, Outcome::kRunning);
  }
  EXPECT_EQ(d.phase(), Defuser::Phase::kApproach);
  per.owns_base = true;   // the other role is done: now it drives, arrives and grips
  std::optional<GripperCommand> first;
  for (int i = 200; i < 400 && !first; ++i) {
    const Actions a = d.step(kT0 + i * 100ms, per);
    first = a.gripper;
    drive(per.pose, a.velocity, 0.1);
  }
  EXPECT_EQ(first, GripperCommand::kOpen);
  // Losing the base at the object (a faster role took it) sends it back to the approach.
  per.owns_base = false;
  (void)d.step(kT0 + 500 * 100ms, per);
  EXPECT_EQ(d.phase(), Defuser::Phase::kApproach);
}

// A world where the object may not be where the goal says (the first report's estimate) and
// the team's table learns where it is once the first approach has missed (a later report).
struct GripWorld {
  Eigen::Vector2d goal_at;                  // the goal's position parameter
  Eigen::Vector2d true_at;                  // where the object is
  Eigen::Vector3d start{0.0, 0.0, 0.0};
  double reach = 0.3;                       // the jaws hold it within this of their point
  std::optional<Eigen::Vector2d> table_after_miss = std::nullopt;   // the objects topic's entry, after a miss
};

struct GripRun {
  Outcome outcome = Outcome::kRunning;
  std::string reason;
  std::vector<Defuser::Phase> phases;
  std::vector<std::pair<Defuser::Phase, RaisedEvent>> events;   // with the phase after the step
  std::vector<Eigen::Vector3d> poses_at_close;                  // the robot's pose at each close
  std::vector<double> heading_error_at_close;                   // to the true object
  Eigen::Vector2d object;
  int approaches = 0;
  Eigen::Vector2d target;
};

GripRun grip_run(const DefuserParams& params, const GripWorld& w) {
  const SafeZone zone{{-4.0, -3.0}, 1.5};
  Defuser d{params, zone};
  GripRun run;
  run.object = w.true_at;
  EXPECT_TRUE(d.start(object_params("object-7", w.goal_at), kT0).has_value());
  Perception per;
  per.pose = w.start;
  SimGripper g;
  bool missed = false;
  const double jaws = 0.45;   // ahead of the robot's centre (cadre-sim's gripper_offset_m)
  for (int i = 0; i < 40000; ++i) {
    const TimePoint now = kT0 + i * 100ms;
    const Eigen::Vector2d ahead{std::cos(per.pose.z()), std::sin(per.pose.z())};
    g.update(now, (per.pose.head<2>() + jaws * ahead - run.object).norm() < w.reach);
    per.gripper = g.phase;
    if (missed && w.table_after_miss) per.known_objects = {KnownObject{"object-7", *w.table_after_miss}};
    Actions a = d.step(now, per);
    if (d.phase() == Defuser::Phase::kRetreat) missed = true;
    if (run.phases.empty() || run.phases.back() != d.phase()) run.phases.push_back(d.phase());
    for (auto& e : a.events) run.events.emplace_back(d.phase(), e);
    if (a.gripper == GripperCommand::kClose) {
      run.poses_at_close.push_back(per.pose);
      const Eigen::Vector2d to = run.object - per.pose.head<2>();
      run.heading_error_at_close.push_back(std::abs(wrap_angle(std::atan2(to.y(), to.x()) - per.pose.z())));
    }
    if (a.gripper) g.command(*a.gripper, now);
    drive(per.pose, a.velocity, 0.1);
    if (g.phase == GripperPhase::kHolding) {
      run.object = per.pose.head<2>() + jaws * Eigen::Vector2d{std::cos(per.pose.z()), std::sin(per.pose.z())};
    }
    if (a.outcome != Outcome::kRunning) {
      run.outcome = a.outcome;
      run.reason = a.reason;
      break;
    }
  }
  run.approaches = d.approaches();
  run.target = d.target();
  return run;
}

// The jaws are ahead of the robot: arriving side-on at the grip point (a path round an obstacle,
// a re-approach) closed them on nothing twice and failed the goal. It turns to face it first.
TEST(Defuser, TurnsToFaceTheObjectBeforeClosing) {
  DefuserParams params;
  params.approaches = 1;   // no second chance: the first approach must grip
  const Eigen::Vector2d obj{3.0, 0.0};
  const GripRun run = grip_run(params, {.goal_at = obj, .true_at = obj, .start = {obj.x() - 0.4, 0.0, std::numbers::pi / 2}});
  EXPECT_EQ(run.outcome, Outcome::kAchieved) << run.reason;
  ASSERT_FALSE(run.heading_error_at_close.empty());
  EXPECT_LE(run.heading_error_at_close.front(), params.face_tolerance + 0.05);
  EXPECT_EQ(run.poses_at_close.size(), 1u) << "gripped at the first close";
  // The contrast: not turning (any heading accepted), the same arrival closes on nothing.
  params.face_tolerance = std::numbers::pi;
  const GripRun side_on = grip_run(params, {.goal_at = obj, .true_at = obj, .start = {obj.x() - 0.4, 0.0, std::numbers::pi / 2}});
  EXPECT_EQ(side_on.outcome, Outcome::kFailed);
}

// sim11, 17 Dec: the DefuseIED goal named the first report's position, about 1 m from the IED;
// two closes there missed and the failed goal ended the mission. After the misses it backs off
// and drives to where the team's table now has the object.
TEST(Defuser, AfterMissedGripsReapproachesTheObjectsLatestKnownPosition) {
  DefuserParams params;
  const GripRun run = grip_run(params, {.goal_at = {5.0, 2.0}, .true_at = {5.0, 3.0}, .table_after_miss = Eigen::Vector2d{5.0, 3.0}});
  EXPECT_EQ(run.outcome, Outcome::kAchieved) << run.reason;
  EXPECT_EQ(run.approaches, 2);
  EXPECT_NEAR((run.target - Eigen::Vector2d{5.0, 3.0}).norm(), 0.0, 1e-9);
  EXPECT_EQ(run.poses_at_close.size(), static_cast<std::size_t>(params.grip_attempts) + 1);
  using P = Defuser::Phase;
  EXPECT_NE(std::find(run.phases.begin(), run.phases.end(), P::kRetreat), run.phases.end());
  // Backed off from where it missed before the next approach.
  EXPECT_LT((run.object - Eigen::Vector2d{-4.0, -3.0}).norm(), 1.5) << "the object ends in the safe zone";
  // The contrast: with one approach (the old rule) the same goal fails.
  params.approaches = 1;
  const GripRun once = grip_run(params, {.goal_at = {5.0, 2.0}, .true_at = {5.0, 3.0}, .table_after_miss = Eigen::Vector2d{5.0, 3.0}});
  EXPECT_EQ(once.outcome, Outcome::kFailed);
  EXPECT_NE(once.reason.find("could not grip object object-7"), std::string::npos) << once.reason;
}

TEST(Defuser, FailsOnlyAfterTheConfiguredNumberOfApproaches) {
  DefuserParams params;
  params.approaches = 3;
  // The object is not where anyone thinks (nothing to grip there), and the table never learns more.
  const GripRun run = grip_run(params, {.goal_at = {4.0, 1.0}, .true_at = {9.0, 9.0}});
  EXPECT_EQ(run.outcome, Outcome::kFailed);
  EXPECT_NE(run.reason.find("6 attempts in 3 approaches"), std::string::npos) << run.reason;
  EXPECT_EQ(run.approaches, 3);
  EXPECT_EQ(run.poses_at_close.size(), 6u);
  // Each new approach starts with a back-off from where it missed: two retreats for three approaches.
  EXPECT_EQ(std::count(run.phases.begin(), run.phases.end(), Defuser::Phase::kRetreat), 2);
  EXPECT_TRUE(run.events.empty()) << "nothing gripped, nothing reported";
}

// While it carries the object the team's table must follow it: identify{object: the goal's
// table id, position: the robot's position} when gripped and again where it drops it.
TEST(Defuser, ReportsTheCarriedObjectByItsTableIdWhenGrippedAndWhereItDropsIt) {
  DefuserParams params;
  const GripRun run = grip_run(params, {.goal_at = {5.0, 2.0}, .true_at = {5.0, 2.0}});
  ASSERT_EQ(run.outcome, Outcome::kAchieved) << run.reason;
  ASSERT_EQ(run.events.size(), 2u);
  using P = Defuser::Phase;
  EXPECT_EQ(run.events[0].first, P::kCarry);
  EXPECT_EQ(run.events[1].first, P::kBackoff);
  for (const auto& [phase, e] : run.events) {
    EXPECT_EQ(e.cls.value(), "identify");
    ASSERT_TRUE(e.params.contains("object"));
    EXPECT_EQ(std::get<std::string>(e.params.at("object")), "object-7");
    ASSERT_TRUE(e.params.contains("position"));
  }
  const auto gripped_at = std::get<reorg::Point>(run.events[0].second.params.at("position"));
  EXPECT_LT(std::hypot(gripped_at.x - 5.0, gripped_at.y - 2.0), 0.8) << "the robot, next to the object";
  const auto dropped_at = std::get<reorg::Point>(run.events[1].second.params.at("position"));
  EXPECT_LT(std::hypot(dropped_at.x + 4.0, dropped_at.y + 3.0), 1.5) << "in the safe zone";
}

TEST(MachineIdentifier, DoesNotSampleWhileAnotherRoleDrivesTheBase) {
  IdentifierParams params;
  MachineIdentifier m{params};
  const Eigen::Vector2d obj{3.0, 0.0};
  ASSERT_TRUE(m.start(object_params("o", obj), kT0).has_value());
  Perception per;
  per.pose = {obj.x() - params.standoff, 0.0, 0.0};
  per.owns_base = false;
  for (int i = 0; i < 100; ++i) {
    const Actions a = m.step(kT0 + i * 100ms, per);
    ASSERT_FALSE(a.request_trace) << "step " << i;
  }
  EXPECT_EQ(m.phase(), MachineIdentifier::Phase::kApproach);
  per.owns_base = true;
  bool requested = false;
  for (int i = 100; i < 300 && !requested; ++i) requested = m.step(kT0 + i * 100ms, per).request_trace;
  EXPECT_TRUE(requested);
  EXPECT_EQ(m.phase(), MachineIdentifier::Phase::kSampling);
  per.owns_base = false;
  (void)m.step(kT0 + 400 * 100ms, per);
  EXPECT_EQ(m.phase(), MachineIdentifier::Phase::kApproach);
}

// --- AreaDivider -------------------------------------------------------------------------

TeamMember member(const std::string& id, bool camera) {
  TeamMember m{reorg::AgentId{id}, {}, std::nullopt};
  m.possesses[reorg::CapabilityId{"Communication"}] = 1.0;
  m.possesses[reorg::CapabilityId{"Movement"}] = 1.0;
  if (camera) m.possesses[reorg::CapabilityId{"SuspiciousObjectDetection"}] = 0.8;
  return m;
}

TEST(AreaDivider, OneEqualAreaPerCapablePatroller) {
  AreaDivider div{AreaDividerParams{}};
  const Polygon monitored{{0, 0}, {30, 0}, {30, 10}, {0, 10}};
  ASSERT_TRUE(div.start(Params{{"area", Value{to_model(monitored)}}}, kT0).has_value());
  Perception per;
  per.team = {member("p1", true), member("p2", true), member("identifier", false), member("p3", true)};
  // Nothing before team_wait_s (3 s): the team's announcements are still settling.
  Actions early = div.step(kT0, per);
  EXPECT_EQ(early.outcome, Outcome::kRunning);
  EXPECT_TRUE(early.events.empty());
  Actions a = div.step(kT0 + std::chrono::seconds{3}, per);
  EXPECT_EQ(a.outcome, Outcome::kAchieved);
  ASSERT_EQ(a.events.size(), 3u);
  double sum = 0.0;
  std::vector<std::string> ids;
  for (const auto& e : a.events) {
    EXPECT_EQ(e.cls.value(), "patrol");
    ids.push_back(std::get<std::string>(e.params.at("area_id")));
    const Polygon strip = from_model(std::get<reorg::Polygon>(e.params.at("area")));
    EXPECT_NEAR(area(strip), 100.0, 1e-6);
    EXPECT_TRUE(is_simple(strip));
    sum += area(strip);
  }
  EXPECT_EQ(ids, (std::vector<std::string>{"A", "B", "C"}));
  EXPECT_NEAR(sum, 300.0, 1e-6);
}

TEST(AreaDivider, PiecesOfAConcaveAreaArePatrollable) {
  // A "C" open to the right: the right-hand strip is two bars joined by a zero-width bridge.
  const Polygon c_shape{{0, 0}, {10, 0}, {10, 3}, {3, 3}, {3, 7}, {10, 7}, {10, 10}, {0, 10}};
  AreaDividerParams params;
  params.areas = 2;
  AreaDivider div{params};
  ASSERT_TRUE(div.start(Params{{"area", Value{to_model(c_shape)}}}, kT0).has_value());
  Actions a = div.step(kT0, Perception{});
  ASSERT_EQ(a.events.size(), 2u);
  for (const auto& e : a.events) {
    const Polygon strip = from_model(std::get<reorg::Polygon>(e.params.at("area")));
    Patroller p{PatrollerParams{}, "p"};
    ASSERT_TRUE(p.start(e.params, kT0).has_value());
    for (double x = 0.05; x < 10.0; x += 0.1) {
      for (double y = 0.05; y < 10.0; y += 0.1) {
        if (contains(strip, {x, y})) {
          ASSERT_LE(distance_to_path(p.path(), {x, y}), 1.0 + 1e-9) << x << "," << y;
        }
      }
    }
  }
}

TEST(AreaDivider, WaitsForTheTeamThenMakesOneArea) {
  AreaDividerParams params;
  params.team_wait_s = 2.0;
  AreaDivider div{params};
  ASSERT_TRUE(div.start(Params{{"area", Value{to_model(kArea)}}}, kT0).has_value());
  Perception per;
  EXPECT_TRUE(div.step(kT0 + 1s, per).events.empty());
  Actions a = div.step(kT0 + 2s, per);
  EXPECT_EQ(a.events.size(), 1u);
  EXPECT_EQ(a.outcome, Outcome::kAchieved);
}

TEST(AreaDivider, AConfiguredCountOverridesTheTeam) {
  AreaDividerParams params;
  params.areas = 5;
  AreaDivider div{params};
  ASSERT_TRUE(div.start(Params{{"area", Value{to_model(kArea)}}}, kT0).has_value());
  EXPECT_EQ(div.step(kT0, Perception{}).events.size(), 5u);
}

TEST(AreaDivider, AreaNamesAreSpreadsheetColumns) {
  EXPECT_EQ(AreaDivider::area_name(0), "A");
  EXPECT_EQ(AreaDivider::area_name(25), "Z");
  EXPECT_EQ(AreaDivider::area_name(26), "AA");
  EXPECT_EQ(AreaDivider::area_name(27), "AB");
}

}  // namespace
}  // namespace cadre::bridge
