// Where the patroller puts what its camera sees, against cadre-sim's ground truth. cadre-sim's
// World (the renderer draws each frame from the robot's true pose when the frame is taken) and its
// emulated P3-AT, the bridge's ARCOS driver over a socketpair, BaseLink, the detector, PoseHistory
// and the Patroller role, with simulated time in 1 ms steps and the processes' timing as they run:
// cadre-sim steps every 20 ms and for each SIP (every 100 ms), renders a frame every 200 ms and
// sends it as JPEG (it arrives kFrameLatency later and is stamped then, as the bridge's camera
// thread stamps it); the bridge ticks every 20 ms (7 ms out of phase with the simulator), records
// the pose of each new SIP, places a frame from the pose interpolated at its stamp once the SIP
// after it has come, and steps the role at 10 Hz.
// Measured: each detection's world position against the object it is of (the nearest within
// 2 m), for the pose at capture and for the rule before it (the loop's pose when the frame was
// processed: the bridge blocked in the camera read since its previous tick, so the pose it had was
// the one read right after the previous frame); and the confirmed reports of the dispose world's
// IED (test/system/data/dispose-world.yaml) against its true position.
// CADRE_CAMERA_SIM_LOG=1 prints the measurements.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "cadre/arcos/base_driver.hpp"
#include "cadre/arcos/transport.hpp"
#include "cadre/bridge/detection_confirm.hpp"
#include "cadre/bridge/pose_history.hpp"
#include "cadre/bridge/robot_config.hpp"
#include "cadre/bridge/roles.hpp"
#include "cadre/bridge_app/base_link.hpp"
#include "cadre/camera/detector.hpp"
#include "cadre/sim_world/world.hpp"

namespace cadre {
namespace {

using namespace std::chrono_literals;
using sim_world::TimePoint;

const std::string kSrc = CADRE_SOURCE_DIR;
const TimePoint kT0 = TimePoint{} + 1000s;
constexpr auto kSimTick = 20ms;
constexpr auto kBridgeTick = 20ms;
constexpr auto kBridgePhase = 7ms;
constexpr auto kFramePeriod = 200ms;
constexpr auto kFrameLatency = 5ms;   // JPEG encoding and the socket
constexpr double kMaxError = 0.5;     // m

struct Stats {
  std::vector<double> errors;
  [[nodiscard]] double max() const { return errors.empty() ? 0.0 : *std::max_element(errors.begin(), errors.end()); }
  [[nodiscard]] double mean() const {
    double s = 0.0;
    for (double e : errors) s += e;
    return errors.empty() ? 0.0 : s / static_cast<double>(errors.size());
  }
  [[nodiscard]] double p95() const {
    if (errors.empty()) return 0.0;
    std::vector<double> v = errors;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(v.size())))];
  }
  [[nodiscard]] std::string show() const {
    return fmt::format("{} detections: mean {:.3f} m, p95 {:.3f} m, max {:.3f} m", errors.size(), mean(), p95(), max());
  }
};

class CameraRig {
 public:
  CameraRig(sim_world::WorldSpec spec, std::size_t robot, Eigen::Vector3d mount)
      : world_(std::move(spec), kT0), robot_(robot), link_(world_.spec().robots[robot].start), mount_(mount) {
    base_ = std::make_unique<arcos::BaseDriver>(arcos::DriverConfig{}, [this]() -> Result<std::unique_ptr<arcos::Transport>> {
      auto pair = arcos::make_socketpair();
      if (!pair) return std::unexpected(pair.error());
      world_.attach_base(robot_, std::move(pair->a));
      return std::unique_ptr<arcos::Transport>(std::make_unique<arcos::FdTransport>(std::move(pair->b), "socketpair"));
    });
    auto det = camera::SuspiciousObjectDetector::create(camera::CameraIntrinsics{});   // as cadre-bridge makes it
    EXPECT_TRUE(det.has_value());
    detector_.emplace(std::move(*det));
  }

  // One millisecond of both processes.
  void advance() {
    t_ += 1ms;
    const auto since = t_ - kT0;
    if (since % kSimTick == 0ms) {
      world_.step(t_);
      if (since % kFramePeriod == 0ms) render();
    } else if (world_.next_base_due() <= t_) {
      world_.step(t_);   // cadre-sim wakes for each SIP
    }
    if ((since - kBridgePhase) % kBridgeTick == 0ms) bridge_tick();
  }

  bool connect() {
    (void)base_->connect(t_);
    for (int i = 0; i < 5000; ++i) {
      advance();
      if (base_->state().connected && base_->state().sips > 0) return true;
    }
    return false;
  }

  // The role's perception at this bridge tick.
  bridge::Perception perception() const {
    bridge::Perception p;
    p.pose = link_.world_pose(base_->state());
    p.ranges = bridge_app::BaseLink::sensing(base_->state(), t_, 1.0);
    p.detections = detections_;
    p.camera_frame = frame_;
    p.frame_pose = frame_pose_;
    p.camera_mount = mount_;
    return p;
  }

  // The role at 10 Hz for `limit`; it drives, or the velocity script does (when given).
  void run(bridge::RoleBehaviour* role, std::chrono::milliseconds limit,
           const std::function<bridge::VelocityCommand(double s)>& script = {}) {
    const TimePoint end = t_ + limit;
    const TimePoint begin = t_;
    int ticks = 0;
    on_tick_ = [&] {
      if (++ticks % 5 != 0) return;
      bridge::VelocityCommand v;
      if (role != nullptr) {
        bridge::Perception p = perception();
        p.owns_base = !script;
        bridge::Actions a = role->step(t_, p);
        for (auto& e : a.events) events_.push_back(std::move(e));
        for (auto& l : a.log) log_.push_back(std::move(l));
        v = a.velocity.value_or(bridge::VelocityCommand{});
      }
      if (script) v = script(bridge::seconds_between(begin, t_));
      base_->set_velocity(v.v, v.w, t_);
    };
    while (t_ < end) advance();
    on_tick_ = nullptr;
    base_->set_velocity(0.0, 0.0, t_);
  }

  // The world position of a detection from `pose`.
  Eigen::Vector2d place(const Eigen::Vector3d& pose, const bridge::Detection& d) const {
    return bridge::detection_position(pose, mount_, d);
  }
  // Distance to the nearest object the camera can see (nullopt: none within 2 m: a false detection).
  std::optional<double> error_of(const Eigen::Vector2d& at) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& o : world_.objects()) best = std::min(best, (o.position - at).norm());
    if (best > 2.0) return std::nullopt;
    return best;
  }

  std::string log() const {
    std::string s;
    for (const auto& l : log_) s += l + "\n";
    return s;
  }

  sim_world::World world_;
  std::size_t robot_;
  bridge_app::BaseLink link_;
  Eigen::Vector3d mount_;
  std::unique_ptr<arcos::BaseDriver> base_;
  std::optional<camera::SuspiciousObjectDetector> detector_;
  TimePoint t_ = kT0;

  // Each detection's error against the object: placed from the pose at capture, by the rule
  // before it, from the true pose (the detector's own error); and the pose's share: the distance
  // between the positions from the pose at capture and from the true pose.
  Stats at_capture, old_rule, detector_only, pose_only;
  double max_range_ = 8.0;
  double min_confidence_ = 0.5;
  int false_detections = 0;
  std::vector<bridge::RaisedEvent> events_;
  std::vector<std::string> log_;

 private:
  struct InFlight {
    cv::Mat image;
    TimePoint arrives;
    Eigen::Vector3d true_pose;
  };

  void render() {
    auto f = world_.render_camera(robot_);
    ASSERT_TRUE(f.has_value());
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", *f, jpeg, {cv::IMWRITE_JPEG_QUALITY, 85});   // as SimServer sends it
    in_flight_.push_back({cv::imdecode(jpeg, cv::IMREAD_COLOR), t_ + kFrameLatency, world_.true_pose(robot_)});
  }

  void bridge_tick() {
    base_->step(t_);
    for (auto& line : link_.update(base_->state(), base_->connection(), base_->take_events())) log_.push_back(line);
    if (base_->state().sips != sips_) {
      sips_ = base_->state().sips;
      (void)poses_.record(t_, link_.world_pose(base_->state()));
    }
    // The camera thread has stamped every frame that arrived by now; the loop takes the newest.
    std::optional<InFlight> got;
    while (!in_flight_.empty() && in_flight_.front().arrives <= t_) {
      got = std::move(in_flight_.front());
      in_flight_.pop_front();
    }
    if (got) {
      auto found = detector_->detect(got->image);
      ASSERT_TRUE(found.has_value());
      Pending p{{}, got->arrives, got->true_pose, pose_at_last_take_};
      for (const auto& d : *found) p.detections.push_back({d.bearing_rad, d.range_m, d.confidence});
      pending_ = std::move(p);
      pose_at_last_take_ = link_.world_pose(base_->state());
    }
    if (pending_) {
      if (auto pose = poses_.at(pending_->captured)) {
        for (const auto& d : pending_->detections) {
          if (d.range_m > max_range_ || d.confidence < min_confidence_) continue;   // the Patroller's filter
          const Eigen::Vector2d at = place(*pose, d);
          const auto e = error_of(at);
          if (!e) {
            ++false_detections;
            continue;
          }
          at_capture.errors.push_back(*e);
          if (auto old = error_of(place(pending_->old_pose, d))) old_rule.errors.push_back(*old);
          if (auto truth = error_of(place(pending_->true_pose, d))) detector_only.errors.push_back(*truth);
          pose_only.errors.push_back((at - place(pending_->true_pose, d)).norm());
        }
        detections_ = std::move(pending_->detections);
        frame_pose_ = *pose;
        ++frame_;
        pending_.reset();
      }
    }
    if (on_tick_) on_tick_();
  }

  struct Pending {
    std::vector<bridge::Detection> detections;
    TimePoint captured;
    Eigen::Vector3d true_pose;
    Eigen::Vector3d old_pose;
  };
  std::deque<InFlight> in_flight_;
  std::optional<Pending> pending_;
  bridge::PoseHistory poses_;
  std::uint64_t sips_ = 0;
  Eigen::Vector3d pose_at_last_take_ = Eigen::Vector3d::Zero();
  std::vector<bridge::Detection> detections_;
  std::uint64_t frame_ = 0;
  Eigen::Vector3d frame_pose_ = Eigen::Vector3d::Zero();
  std::function<void()> on_tick_;
};

bridge::RobotConfig patroller_config() {
  auto cfg = bridge::load_robot_config(kSrc + "/config/robots/patroller.yaml");
  EXPECT_TRUE(cfg.has_value()) << cfg.error().message;
  return *cfg;
}

void print(const std::string& what, const CameraRig& rig) {
  if (std::getenv("CADRE_CAMERA_SIM_LOG") == nullptr) return;
  std::fprintf(stderr,
               "%s\n  pose at capture: %s\n  old rule:        %s\n  true pose:       %s\n  pose's share:    %s\n"
               "  false detections: %d\n",
               what.c_str(), rig.at_capture.show().c_str(), rig.old_rule.show().c_str(), rig.detector_only.show().c_str(),
               rig.pose_only.show().c_str(), rig.false_detections);
}

// The robot drives and turns at up to 1 rad/s (the patroller's max_turn_rate) among objects:
// weaving left and right while it drives, then turning on the spot both ways, then backing up.
// A Patroller sees the frames (the script drives): each object is reported once, within half a
// metre; each detection within 8 m is placed within half a metre, and the pose's share of that
// is under 0.1 m. The rule before put some detections more than half a metre off.
TEST(PoseAtCapture, DetectionsArePlacedWithinHalfAMetreWhileTheRobotDrivesAndTurns) {
  auto spec = sim_world::load_world_file(kSrc + "/config/worlds/ied-lab.yaml");
  ASSERT_TRUE(spec.has_value()) << spec.error().message;
  spec->robots[0].start = {4.0, 2.0, std::numbers::pi / 2};   // patroller-1, inert-1 (4, 6) 4 m ahead
  // Around the spot it turns on: ahead-right, left, behind-left, right.
  spec->objects.push_back({"box-1", sim_world::ObjectKind::kIed, {7.5, 5.0}, 0.30, 0.20});
  spec->objects.push_back({"box-2", sim_world::ObjectKind::kInert, {0.8, 5.5}, 0.30, 0.20});
  spec->objects.push_back({"box-3", sim_world::ObjectKind::kIed, {1.2, 0.6}, 0.30, 0.20});
  spec->objects.push_back({"box-4", sim_world::ObjectKind::kInert, {8.5, 2.8}, 0.30, 0.20});
  std::vector<Eigen::Vector2d> near;   // the objects within 8 m of the route
  for (const auto& o : spec->objects) {
    if ((o.position - Eigen::Vector2d{4.0, 4.0}).norm() < 6.0) near.push_back(o.position);
  }
  ASSERT_EQ(near.size(), 5u);
  const bridge::RobotConfig cfg = patroller_config();
  CameraRig rig(std::move(*spec), 0, Eigen::Vector3d::Zero());   // cadre-sim draws from the robot's origin
  ASSERT_TRUE(rig.connect()) << rig.log();
  bridge::Patroller patroller{*cfg.patroller, bridge::ObjectIds{"patroller-1.1"}, cfg.navigation};
  const bridge::Polygon area{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  ASSERT_TRUE(patroller.start({{"area_id", reorg::Value{std::string{"A"}}}, {"area", reorg::Value{bridge::to_model(area)}}}, rig.t_)
                  .has_value());
  rig.run(&patroller, 30s, [](double s) {
    if (s < 12.0) return bridge::VelocityCommand{0.2, 0.6 * std::sin(2.0 * std::numbers::pi * s / 4.0)};  // weave
    if (s < 24.0) return bridge::VelocityCommand{0.0, s < 18.0 ? 1.0 : -1.0};                           // spin
    return bridge::VelocityCommand{-0.3, 0.0};
  });
  print("drive and turn (mount 0)", rig);
  ASSERT_GT(rig.at_capture.errors.size(), 100u) << "the objects were seen";
  EXPECT_LT(rig.at_capture.max(), kMaxError) << rig.at_capture.show();
  EXPECT_LT(rig.pose_only.max(), 0.1) << rig.pose_only.show();
  EXPECT_GT(rig.old_rule.max(), kMaxError) << "the rule before: the pose read before the camera's wait\n"
                                           << rig.old_rule.show();
  EXPECT_EQ(rig.false_detections, 0);
  std::vector<int> reports(near.size(), 0);
  for (const auto& e : rig.events_) {
    if (e.cls.value() != "identify") continue;
    const Eigen::Vector2d at = bridge::from_model(std::get<reorg::Point>(e.params.at("position")));
    std::size_t best = 0;
    for (std::size_t k = 1; k < near.size(); ++k) {
      if ((near[k] - at).norm() < (near[best] - at).norm()) best = k;
    }
    ++reports[best];
    EXPECT_LT((near[best] - at).norm(), kMaxError) << at.transpose() << " for " << near[best].transpose() << "\n" << rig.log();
  }
  for (std::size_t k = 0; k < near.size(); ++k) {
    EXPECT_EQ(reports[k], 1) << "the object at " << near[k].transpose() << "\n" << rig.log();
  }
}

// The system test's world: the patroller (config/robots/patroller.yaml) patrols the 8 x 8 m area
// as the area divider gives it; its confirmed report of the IED is within half a metre of it.
// Returns the report's distance from the IED.
double dispose_world_report(const Eigen::Vector3d& mount, const std::string& what) {
  auto spec = sim_world::load_world_file(kSrc + "/test/system/data/dispose-world.yaml");
  EXPECT_TRUE(spec.has_value()) << spec.error().message;
  const Eigen::Vector2d ied = spec->objects.at(0).position;
  const bridge::RobotConfig cfg = patroller_config();
  EXPECT_TRUE(cfg.patroller && cfg.devices.camera);
  CameraRig rig(std::move(*spec), 0, mount);
  EXPECT_TRUE(rig.connect()) << rig.log();
  bridge::Patroller patroller{*cfg.patroller, bridge::ObjectIds{"patroller-1.1"}, cfg.navigation};
  const bridge::Polygon area{{0, 0}, {8, 0}, {8, 8}, {0, 8}};
  EXPECT_TRUE(patroller.start({{"area_id", reorg::Value{std::string{"A"}}}, {"area", reorg::Value{bridge::to_model(area)}}}, rig.t_)
                  .has_value());
  rig.run(&patroller, 30s);   // the IED is in view from the start
  print(what, rig);
  std::vector<Eigen::Vector2d> reports;
  for (const auto& e : rig.events_) {
    if (e.cls.value() == "identify") reports.push_back(bridge::from_model(std::get<reorg::Point>(e.params.at("position"))));
  }
  EXPECT_EQ(reports.size(), 1u) << rig.log();
  EXPECT_LT(rig.at_capture.max(), kMaxError) << rig.at_capture.show();
  if (reports.empty()) return std::numeric_limits<double>::infinity();
  const double off = (reports[0] - ied).norm();
  if (std::getenv("CADRE_CAMERA_SIM_LOG") != nullptr) std::fprintf(stderr, "  report %.3f m from the IED\n", off);
  return off;
}

TEST(PoseAtCapture, TheDisposeWorldsIedIsReportedOnceWithinHalfAMetreOfIt) {
  // cadre-sim draws from the robot's origin: the mount it has.
  EXPECT_LT(dispose_world_report(Eigen::Vector3d::Zero(), "dispose world, Patroller, mount 0"), kMaxError);
}

TEST(PoseAtCapture, WithPatrollerYamlsMountTheDisposeWorldsIedIsStillWithinHalfAMetre) {
  // What the system test runs: patroller.yaml's mount is 0.20 m ahead (a real P3-AT's), which
  // cadre-sim does not model, so every position is up to 0.20 m too far along the line of sight.
  const bridge::RobotConfig cfg = patroller_config();
  ASSERT_TRUE(cfg.devices.camera.has_value());
  EXPECT_LT(dispose_world_report(cfg.devices.camera->mount, "dispose world, Patroller, patroller.yaml's mount"),
            kMaxError);
}

}  // namespace
}  // namespace cadre
