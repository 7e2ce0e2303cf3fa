// cadre::sim_client against SimServer in the same process: the camera framing, connect_sim_can
// with a PayloadBus, connect_sim_camera with the detector, and the errors when the sim is gone.
// The server is stepped by hand (poll_io + tick with simulated time): no sleeps.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>

#include <opencv2/core.hpp>

#include "cadre/camera/detector.hpp"
#include "cadre/can/payload_bus.hpp"
#include "cadre/sim_client/camera_framing.hpp"
#include "cadre/sim_client/sim_client.hpp"
#include "cadre/sim_world/server.hpp"
#include "cadre/sim_world/world.hpp"

namespace cadre::sim_client {
namespace {

using namespace std::chrono_literals;
using sim_world::TimePoint;

TEST(CameraFraming, HeaderRoundTripsAndBadHeadersAreRejected) {
  const FrameHeader h{640, 480, 7, 12345};
  const auto bytes = encode_frame_header(h);
  EXPECT_EQ(bytes[0], 'C');
  EXPECT_EQ(bytes[4], 0x80);   // 640 little-endian
  EXPECT_EQ(bytes[5], 0x02);
  auto back = decode_frame_header(bytes);
  ASSERT_TRUE(back);
  EXPECT_EQ(*back, h);
  auto bad = bytes;
  bad[0] = 'X';
  EXPECT_EQ(decode_frame_header(bad).error().code, ErrorCode::kInvalidInput);
  EXPECT_EQ(decode_frame_header(std::span(bytes).first(10)).error().code, ErrorCode::kInvalidInput);
  EXPECT_EQ(decode_frame_header(encode_frame_header({640, 480, 0, kMaxFramePayload + 1})).error().code, ErrorCode::kTooLarge);
  EXPECT_FALSE(decode_frame_header(encode_frame_header({0, 480, 0, 10})));
}

TEST(SimPath, OnlySimSpecsArePaths) {
  EXPECT_EQ(sim_path("sim:/tmp/a.can"), "/tmp/a.can");
  EXPECT_FALSE(sim_path("can0"));
  EXPECT_FALSE(sim_path("sim:"));
}

TEST(SimClient, ConnectingWithNoSimulatorSaysSo) {
  auto c = connect_sim_can("/nonexistent-dir/r.can");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().code, ErrorCode::kIo);
  EXPECT_NE(c.error().message.find("is cadre-sim running"), std::string::npos) << c.error().message;
  EXPECT_FALSE(connect_sim_camera("/nonexistent-dir/r.camera"));
}

class ServerRig : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/cadre-sim-test-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    auto spec = sim_world::parse_world(
        "world: t\narea: [[0, 0], [20, 0], [20, 20], [0, 20]]\nsafe_zone: [[15, 0], [20, 0], [20, 5]]\n"
        "camera: {width: 320, height: 240, hfov_deg: 60, rate_hz: 5}\n"
        "objects:\n  - {id: ied-1, kind: ied, position: [5.5, 10.0]}\n"
        "robots:\n  - {id: r1, start: [3, 10, 0], devices: [trace_detector, gripper, camera]}\n",
        "t.yaml");
    ASSERT_TRUE(spec) << spec.error().message;
    world_ = std::make_unique<sim_world::World>(std::move(*spec), t_);
    auto server = sim_world::SimServer::create(*world_, {.run_dir = dir_});
    ASSERT_TRUE(server) << server.error().message;
    server_ = std::move(*server);
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }
  void pump(std::chrono::milliseconds d) {
    const auto end = t_ + d;
    while (t_ < end) {
      t_ += 20ms;
      server_->poll_io(0ms);
      server_->tick(t_);
      if (bus_) (void)bus_->step(t_);
    }
  }

  std::string dir_;
  TimePoint t_ = TimePoint{} + 100s;
  std::unique_ptr<sim_world::World> world_;
  std::unique_ptr<sim_world::SimServer> server_;
  std::optional<can::PayloadBus> bus_;
};

TEST_F(ServerRig, PayloadBusOverConnectSimCanSeesHeartbeatsAndATrace) {
  auto stream = connect_sim_can(dir_ + "/r1.can");
  ASSERT_TRUE(stream) << stream.error().message;
  auto bus = can::PayloadBus::create(**stream, can::default_payload_config());
  ASSERT_TRUE(bus);
  bus_.emplace(std::move(*bus));
  pump(40ms);   // accept
  ASSERT_TRUE(bus_->start(t_));
  pump(500ms);
  EXPECT_GT(bus_->counters().heartbeats, 2u);
  EXPECT_EQ(bus_->capability(can::kExplosiveDeviceDetection), 1.0);
  EXPECT_EQ(bus_->capability(can::kExplosiveDeviceDisposal), 1.0);
  ASSERT_TRUE(bus_->request_sample(t_));
  pump(100ms);
  ASSERT_TRUE(bus_->last_trace());
  EXPECT_EQ(bus_->last_trace()->alarm, can::TraceAlarm::kNone);   // 2.5 m from the IED
  // Silence the detector from the simulator's side: its capability falls, the gripper's stays.
  EXPECT_EQ(world_->command("silence r1 trace"), "ok silence r1 trace");
  pump(600ms);
  EXPECT_EQ(bus_->capability(can::kExplosiveDeviceDetection), 0.0);
  EXPECT_EQ(bus_->capability(can::kExplosiveDeviceDisposal), 1.0);
}

TEST_F(ServerRig, ConnectSimCameraReceivesFramesTheDetectorUnderstands) {
  auto cam = connect_sim_camera(dir_ + "/r1.camera", {.timeout = 500ms});
  ASSERT_TRUE(cam) << cam.error().message;
  pump(300ms);   // accept, then at least one frame
  auto f = (*cam)->next();
  ASSERT_TRUE(f) << f.error().message;
  ASSERT_TRUE(f->has_value());
  const cv::Mat& img = (*f)->image;
  EXPECT_EQ(img.cols, 320);
  EXPECT_EQ(img.rows, 240);
  EXPECT_EQ(img.type(), CV_8UC3);
  auto k = camera::CameraIntrinsics::from_hfov(320, 240, camera::deg_to_rad(60.0));
  auto det = camera::SuspiciousObjectDetector::create(*k);
  ASSERT_TRUE(det);
  auto found = det->detect(img);
  ASSERT_TRUE(found);
  ASSERT_EQ(found->size(), 1u);
  EXPECT_NEAR((*found)[0].range_m, 2.5, 0.4);
  EXPECT_EQ((*cam)->describe(), "sim:" + dir_ + "/r1.camera");

  // Blackout: the frames go dark.
  EXPECT_EQ(world_->command("blackout r1"), "ok blackout r1");
  pump(400ms);
  auto dark = (*cam)->next();
  ASSERT_TRUE(dark && dark->has_value());
  EXPECT_TRUE(det->detect((*dark)->image)->empty());
  EXPECT_LT(cv::mean((*dark)->image)[2], 20.0);

  // The simulator goes away: a clear error, then reconnection attempts fail clearly too.
  server_.reset();
  auto gone = (*cam)->next();
  ASSERT_FALSE(gone);
  EXPECT_NE(gone.error().message.find("closed"), std::string::npos) << gone.error().message;
  auto again = (*cam)->next();
  ASSERT_FALSE(again);
  EXPECT_NE(again.error().message.find("is cadre-sim running"), std::string::npos) << again.error().message;
}

TEST_F(ServerRig, ASlowCameraClientMakesTheServerDropFramesNotBlock) {
  auto cam = connect_sim_camera(dir_ + "/r1.camera", {.timeout = 500ms});
  ASSERT_TRUE(cam);
  pump(20s);   // 100 frames offered, none read
  const auto status = world_->status_json();
  const auto pos = status.find("\"frames_dropped\":");
  ASSERT_NE(pos, std::string::npos);
  EXPECT_GT(std::stoi(status.substr(pos + 17)), 10) << status;
  auto f = (*cam)->next();   // still works, and returns the newest frame buffered
  ASSERT_TRUE(f && f->has_value());
}

TEST_F(ServerRig, SocketsAreRemovedWhenTheServerEnds) {
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/r1.can"));
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/r1.camera"));
  server_.reset();
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/r1.can"));
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/r1.camera"));
}

}  // namespace
}  // namespace cadre::sim_client
