// cadre-sim's World: the world-file loader's errors, and one robot stepped with simulated time,
// driven by the unchanged clients (arcos::BaseDriver over a socketpair, can::PayloadBus over a
// frame pipe, the camera detector on rendered frames), and the fault knobs.
#include <gtest/gtest.h>

#include <chrono>
#include <optional>

#include <opencv2/core.hpp>

#include "cadre/arcos/base_driver.hpp"
#include "cadre/camera/detector.hpp"
#include "cadre/can/payload_bus.hpp"
#include "cadre/sim_world/world.hpp"
#include "cadre/sim_world/world_spec.hpp"

namespace cadre::sim_world {
namespace {

using namespace std::chrono_literals;

const TimePoint kT0 = TimePoint{} + 1000s;

std::string one_robot_world(const std::string& start, const std::string& devices, const std::string& extra = "") {
  return "world: test\n"
         "area: [[0, 0], [20, 0], [20, 20], [0, 20]]\n"
         "safe_zone: [[15, 0], [20, 0], [20, 5], [15, 5]]\n"
         "camera: {width: 320, height: 240, hfov_deg: 60, rate_hz: 5}\n"
         "objects:\n"
         "  - {id: ied-1, kind: ied, position: [5.0, 10.0]}\n"
         "  - {id: inert-1, kind: inert, position: [12.0, 10.0]}\n"
         "obstacles:\n"
         "  - {id: box, polygon: [[8, 2], [9, 2], [9, 4], [8, 4]]}\n" +
         extra +
         "robots:\n"
         "  - {id: r1, start: " + start + ", devices: " + devices + "}\n";
}

WorldSpec parse_ok(const std::string& text) {
  auto s = parse_world(text, "test.yaml");
  EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().message);
  return s ? *s : WorldSpec{};
}

std::string parse_error(const std::string& text) {
  auto s = parse_world(text, "test.yaml");
  EXPECT_FALSE(s.has_value());
  return s ? std::string{} : s.error().message;
}

// --- loader ------------------------------------------------------------------------------------

TEST(WorldFile, TheShippedWorldsLoad) {
  auto lab = load_world_file(std::string(CADRE_SOURCE_DIR) + "/config/worlds/ied-lab.yaml");
  ASSERT_TRUE(lab) << lab.error().message;
  EXPECT_EQ(lab->robots.size(), 5u);
  EXPECT_EQ(std::count_if(lab->objects.begin(), lab->objects.end(), [](const auto& o) { return o.kind == ObjectKind::kIed; }), 2);
  auto sim11 = load_world_file(std::string(CADRE_SOURCE_DIR) + "/config/worlds/sim11.yaml");
  ASSERT_TRUE(sim11) << sim11.error().message;
  EXPECT_EQ(sim11->robots.size(), 11u);
}

TEST(WorldFile, StartHeadingIsInDegrees) {
  const auto s = parse_ok(one_robot_world("[1, 2, 90]", "[base]"));
  ASSERT_EQ(s.robots.size(), 1u);
  EXPECT_NEAR(s.robots[0].start.z(), std::numbers::pi / 2, 1e-9);
  EXPECT_TRUE(s.robots[0].devices.base);
  EXPECT_FALSE(s.robots[0].devices.camera);
}

TEST(WorldFile, UnknownKeyNamesLineAndColumn) {
  const auto m = parse_error(one_robot_world("[1, 2, 0]", "[base]", "colour: red\n"));
  EXPECT_NE(m.find("test.yaml:10:1: error: unknown key 'colour' in the top level"), std::string::npos) << m;
}

TEST(WorldFile, BadKindIsRejected) {
  const auto m = parse_error(
      "world: w\narea: [[0,0],[5,0],[5,5]]\nsafe_zone: [[0,0],[1,0],[1,1]]\nobjects:\n"
      "  - {id: a, kind: bomb, position: [1, 0.5]}\nrobots:\n  - {id: r, start: [1, 0.5, 0], devices: [base]}\n");
  EXPECT_NE(m.find("test.yaml:5:"), std::string::npos) << m;
  EXPECT_NE(m.find("kind: ied or kind: inert"), std::string::npos) << m;
}

TEST(WorldFile, ObjectOutsideTheAreaIsRejected) {
  const auto m = parse_error(one_robot_world("[1, 1, 0]", "[base]").replace(
      one_robot_world("[1, 1, 0]", "[base]").find("[5.0, 10.0]"), 11, "[25.0, 1.0]"));
  EXPECT_NE(m.find("outside the area"), std::string::npos) << m;
}

TEST(WorldFile, RobotInsideAnObstacleIsRejected) {
  const auto m = parse_error(one_robot_world("[8.5, 3, 0]", "[base]"));
  EXPECT_NE(m.find("starts inside obstacle 'box'"), std::string::npos) << m;
  EXPECT_NE(m.find("test.yaml:11:"), std::string::npos) << m;
}

TEST(WorldFile, DuplicateIdsAndUnknownDevicesAreRejected) {
  const auto laser = parse_error(one_robot_world("[1, 1, 0]", "[base, laser]"));
  EXPECT_NE(laser.find("has the device 'laser'"), std::string::npos) << laser;
  EXPECT_NE(parse_error(one_robot_world("[1, 1, 0]", "[base, base]")).find("lists 'base' twice"), std::string::npos);
  auto text = one_robot_world("[1, 1, 0]", "[base]") + "  - {id: ied-1, start: [2, 2, 0], devices: [base]}\n";
  EXPECT_NE(parse_error(text).find("the id 'ied-1' is used twice"), std::string::npos);
}

TEST(WorldFile, SyntaxErrorsAndMissingFilesAreClear) {
  const auto m = parse_error("world: [unclosed\n");
  EXPECT_NE(m.find("test.yaml:"), std::string::npos) << m;
  EXPECT_NE(m.find("YAML syntax error"), std::string::npos) << m;
  auto missing = load_world_file("/nonexistent/w.yaml");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kIo);
  EXPECT_NE(parse_error("world: w\narea: [[0,0],[1,1]]\n").find("fewer than 3 vertices"), std::string::npos);
  EXPECT_NE(parse_error("world: w\narea: [[0,0],[1,0],[0,1]]\nsafe_zone: [[0,0],[1,0],[0,1]]\n").find("no robots"),
            std::string::npos);
}

// --- one robot, stepped ----------------------------------------------------------------------------

// The World and the clients a bridge would use, in one thread with simulated time.
class Rig {
 public:
  explicit Rig(const std::string& text) : world_(parse_ok(text), kT0) {
    if (world_.base(0) != nullptr) {
      base_ = std::make_unique<arcos::BaseDriver>(arcos::DriverConfig{}, [this]() -> Result<std::unique_ptr<arcos::Transport>> {
        auto pair = arcos::make_socketpair();
        if (!pair) return std::unexpected(pair.error());
        world_.attach_base(0, std::move(pair->a));
        return std::unique_ptr<arcos::Transport>(std::make_unique<arcos::FdTransport>(std::move(pair->b), "socketpair"));
      });
    }
    if (world_.trace_detector(0) != nullptr || world_.gripper(0) != nullptr) {
      auto pipe = can::make_frame_pipe();
      EXPECT_TRUE(pipe);
      host_ = std::move(pipe->host);
      world_.attach_can(0, std::move(pipe->node));
      can::PayloadBusConfig cfg;
      if (world_.trace_detector(0)) cfg.nodes.push_back({can::PayloadKind::kTraceDetector, can::kDefaultTraceDetectorNode});
      if (world_.gripper(0)) cfg.nodes.push_back({can::PayloadKind::kGripper, can::kDefaultGripperNode});
      auto bus = can::PayloadBus::create(*host_, cfg);
      EXPECT_TRUE(bus);
      bus_.emplace(std::move(*bus));
      EXPECT_TRUE(bus_->start(t_));
    }
  }

  void run_for(std::chrono::milliseconds d) {
    const auto end = t_ + d;
    while (t_ < end) {
      t_ += 10ms;
      world_.step(t_);
      if (base_) base_->step(t_);
      if (bus_) {
        auto u = bus_->step(t_);
        for (auto& tr : u.traces) traces_.push_back(tr);
      }
    }
  }
  bool run_until(std::chrono::milliseconds limit, const std::function<bool()>& done) {
    const auto end = t_ + limit;
    while (t_ < end) {
      run_for(10ms);
      if (done()) return true;
    }
    return false;
  }
  bool connect_base() {
    (void)base_->connect(t_);
    return run_until(5s, [&] { return base_->state().connected && base_->state().sips > 0; });
  }
  std::optional<can::TraceReading> sample() {
    traces_.clear();
    auto seq = bus_->request_sample(t_);
    EXPECT_TRUE(seq) << (seq ? "" : seq.error().message);
    if (!seq) return std::nullopt;
    run_for(50ms);
    for (auto& tr : traces_) {
      if (tr.sequence == *seq) return tr;
    }
    return std::nullopt;
  }
  // Drives at v m/s, w rad/s for d (the driver resends at its refresh period).
  void drive(double v, double w, std::chrono::milliseconds d) {
    const auto end = t_ + d;
    while (t_ < end) {
      base_->set_velocity(v, w, t_);
      run_for(100ms);
    }
    base_->set_velocity(0, 0, t_);
    run_for(300ms);
  }

  World world_;
  std::unique_ptr<arcos::BaseDriver> base_;
  std::unique_ptr<can::FrameStream> host_;
  std::optional<can::PayloadBus> bus_;
  std::vector<can::TraceReading> traces_;
  TimePoint t_ = kT0;
};

TEST(World, BaseDriverMovesTheTruePose) {
  Rig rig(one_robot_world("[2, 10, 0]", "[base]"));
  ASSERT_TRUE(rig.connect_base());
  rig.drive(0.5, 0.0, 2000ms);
  const auto p = rig.world_.true_pose(0);
  EXPECT_GT(p.x(), 2.8);
  EXPECT_NEAR(p.y(), 10.0, 0.05);
  // Odometry starts at zero where the robot was switched on; the true pose is the world's.
  EXPECT_NEAR(rig.base_->state().pose.x(), p.x() - 2.0, 0.05);
}

TEST(World, ARobotStopsAtAnObstacle) {
  Rig rig(one_robot_world("[6, 3, 0]", "[base]"));   // the box's face is at x = 8
  ASSERT_TRUE(rig.connect_base());
  rig.drive(0.5, 0.0, 6000ms);
  const auto p = rig.world_.true_pose(0);
  EXPECT_TRUE(rig.world_.blocked(0));
  EXPECT_LT(p.x(), 8.0 - 0.3 + 0.02);
  EXPECT_GT(p.x(), 7.5);
}

TEST(World, PayloadBusSeesHeartbeatsAndTheTraceDetectorSmellsANearbyIed) {
  Rig near(one_robot_world("[5.5, 10, 0]", "[base, trace_detector]"));
  ASSERT_TRUE(near.run_until(2s, [&] { return near.bus_->capability(can::kExplosiveDeviceDetection) == 1.0; }));
  EXPECT_GT(near.bus_->counters().heartbeats, 0u);
  auto r = near.sample();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->alarm, can::TraceAlarm::kAlarm);

  Rig far(one_robot_world("[2, 10, 0]", "[base, trace_detector]"));
  ASSERT_TRUE(far.run_until(2s, [&] { return far.bus_->capability(can::kExplosiveDeviceDetection) == 1.0; }));
  auto f = far.sample();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->alarm, can::TraceAlarm::kNone);
  // An inert object smells of nothing.
  Rig inert(one_robot_world("[12.5, 10, 0]", "[base, trace_detector]"));
  ASSERT_TRUE(inert.run_until(2s, [&] { return inert.bus_->capability(can::kExplosiveDeviceDetection) == 1.0; }));
  auto i = inert.sample();
  ASSERT_TRUE(i);
  EXPECT_EQ(i->alarm, can::TraceAlarm::kNone);
}

TEST(World, TheGripperCarriesAnIedIntoTheSafeZoneWhereItIsDisposed) {
  // The IED at (14, 2.5), the robot 0.45 m behind it facing +x; the safe zone starts at x = 15.
  std::string text = one_robot_world("[13.55, 2.5, 0]", "[base, gripper]");
  text.replace(text.find("[5.0, 10.0]"), 11, "[14.0, 2.5]");
  Rig rig(text);
  ASSERT_TRUE(rig.connect_base());
  ASSERT_TRUE(rig.run_until(2s, [&] { return rig.bus_->capability(can::kExplosiveDeviceDisposal) == 1.0; }));
  ASSERT_TRUE(rig.bus_->command_gripper(can::GripperCommandKind::kClose, 60, rig.t_));
  ASSERT_TRUE(rig.run_until(4s, [&] { return rig.world_.object("ied-1")->state == ObjectState::kCarried; }));
  EXPECT_EQ(*rig.world_.object("ied-1")->carried_by, 0u);
  EXPECT_EQ(rig.bus_->last_gripper()->state, can::GripperState::kHolding);
  rig.drive(0.5, 0.0, 4000ms);   // 2 m: the jaws end near x = 16
  const auto carried = rig.world_.object("ied-1")->position;
  EXPECT_NEAR(carried.x(), rig.world_.true_pose(0).x() + 0.45, 0.01);   // it followed the jaws
  EXPECT_EQ(rig.world_.object("ied-1")->state, ObjectState::kCarried);
  ASSERT_TRUE(rig.bus_->command_gripper(can::GripperCommandKind::kOpen, 60, rig.t_));
  ASSERT_TRUE(rig.run_until(4s, [&] { return rig.world_.object("ied-1")->state != ObjectState::kCarried; }));
  const auto o = rig.world_.object("ied-1");
  EXPECT_EQ(o->state, ObjectState::kDisposed) << "released at " << o->position.transpose();
  // A disposed IED no longer smells or shows.
  EXPECT_GT(o->position.x(), 15.0);
}

TEST(World, AnObjectReleasedOutsideTheSafeZoneStaysThere) {
  Rig rig(one_robot_world("[4.55, 10, 0]", "[base, gripper]"));
  ASSERT_TRUE(rig.connect_base());
  ASSERT_TRUE(rig.run_until(2s, [&] { return rig.bus_->capability(can::kExplosiveDeviceDisposal) == 1.0; }));
  ASSERT_TRUE(rig.bus_->command_gripper(can::GripperCommandKind::kClose, 60, rig.t_));
  ASSERT_TRUE(rig.run_until(4s, [&] { return rig.world_.object("ied-1")->state == ObjectState::kCarried; }));
  rig.drive(0.5, 0.0, 2000ms);
  ASSERT_TRUE(rig.bus_->command_gripper(can::GripperCommandKind::kOpen, 60, rig.t_));
  ASSERT_TRUE(rig.run_until(4s, [&] { return rig.world_.object("ied-1")->state != ObjectState::kCarried; }));
  EXPECT_EQ(rig.world_.object("ied-1")->state, ObjectState::kInPlace);
  EXPECT_GT(rig.world_.object("ied-1")->position.x(), 5.8);
}

TEST(World, TheCameraSeesTheIedInFront) {
  Rig rig(one_robot_world("[2, 10, 0]", "[base, camera]"));
  auto frame = rig.world_.render_camera(0);
  ASSERT_TRUE(frame) << frame.error().message;
  auto k = camera::CameraIntrinsics::from_hfov(320, 240, camera::deg_to_rad(60.0));
  ASSERT_TRUE(k);
  auto det = camera::SuspiciousObjectDetector::create(*k);
  ASSERT_TRUE(det);
  auto found = det->detect(*frame);
  ASSERT_TRUE(found);
  // The IED 3 m ahead and, behind it on the same line, the inert look-alike 10 m ahead.
  ASSERT_EQ(found->size(), 2u);
  auto nearest = std::min_element(found->begin(), found->end(),
                                  [](const auto& a, const auto& b) { return a.range_m < b.range_m; });
  EXPECT_NEAR(nearest->range_m, 3.0, 0.5);
  EXPECT_NEAR(nearest->bearing_rad, 0.0, 0.05);
}

TEST(World, KillSilencesEverythingAndReviveBringsItBack) {
  Rig rig(one_robot_world("[5.5, 10, 0]", "[base, trace_detector, camera]"));
  ASSERT_TRUE(rig.connect_base());
  ASSERT_TRUE(rig.run_until(2s, [&] { return rig.bus_->capability(can::kExplosiveDeviceDetection) == 1.0; }));
  EXPECT_EQ(rig.world_.command("kill r1"), "ok kill r1");
  const auto sips = rig.base_->state().sips;
  rig.run_for(3s);
  EXPECT_FALSE(rig.base_->state().connected);           // the link timed out
  EXPECT_LE(rig.base_->state().sips, sips + 1);
  EXPECT_EQ(rig.bus_->capability(can::kExplosiveDeviceDetection), 0.0);   // heartbeats lost
  auto frame = rig.world_.render_camera(0);
  ASSERT_TRUE(frame);
  EXPECT_LT(cv::mean(*frame)[0] + cv::mean(*frame)[1] + cv::mean(*frame)[2], 30.0);   // black
  EXPECT_EQ(rig.world_.command("revive r1"), "ok revive r1");
  EXPECT_TRUE(rig.run_until(15s, [&] {
    return rig.base_->state().connected && rig.bus_->capability(can::kExplosiveDeviceDetection) == 1.0;
  }));
  auto again = rig.world_.render_camera(0);
  EXPECT_GT(cv::mean(*again)[0] + cv::mean(*again)[1] + cv::mean(*again)[2], 100.0);
}

TEST(World, StallStopsTheBaseAndSilenceDropsOneNode) {
  Rig rig(one_robot_world("[2, 10, 0]", "[base, trace_detector, gripper]"));
  ASSERT_TRUE(rig.connect_base());
  ASSERT_TRUE(rig.run_until(2s, [&] { return rig.bus_->capability(can::kExplosiveDeviceDisposal) == 1.0; }));
  EXPECT_EQ(rig.world_.command("stall r1"), "ok stall r1");
  rig.drive(0.5, 0.0, 1000ms);
  EXPECT_NEAR(rig.world_.true_pose(0).x(), 2.0, 1e-6);
  EXPECT_TRUE(rig.base_->state().left_stalled);
  EXPECT_EQ(rig.world_.command("silence r1 gripper"), "ok silence r1 gripper");
  rig.run_for(1s);
  EXPECT_EQ(rig.bus_->capability(can::kExplosiveDeviceDisposal), 0.0);
  EXPECT_EQ(rig.bus_->capability(can::kExplosiveDeviceDetection), 1.0);
}

TEST(World, CommandsAreCheckedAndStatusIsJson) {
  Rig rig(one_robot_world("[2, 10, 0]", "[base]"));
  EXPECT_EQ(rig.world_.command("kill nobody").rfind("error unknown robot 'nobody'", 0), 0u);
  EXPECT_EQ(rig.world_.command("blackout r1"), "error robot 'r1' has no camera");
  EXPECT_EQ(rig.world_.command("silence r1 laser").rfind("error", 0), 0u);
  EXPECT_EQ(rig.world_.command("fly r1").rfind("error unknown command 'fly'", 0), 0u);
  const auto s = rig.world_.command("status");
  ASSERT_EQ(s.rfind("ok status {", 0), 0u) << s;
  EXPECT_NE(s.find("\"id\":\"r1\""), std::string::npos);
  EXPECT_NE(s.find("\"state\":\"in_place\""), std::string::npos);
}

}  // namespace
}  // namespace cadre::sim_world
