// CameraHealth: live, black, frozen, stalled and unreadable cameras.
#include <chrono>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "cadre/camera/health.hpp"

using namespace cadre::camera;
using std::chrono::milliseconds;

namespace {

// A textured frame with fresh sensor noise each call, like a live camera.
Frame live_frame(std::uint64_t n, milliseconds at) {
  cv::Mat img(48, 64, CV_8UC3, cv::Scalar(90, 120, 140));
  cv::RNG rng(n + 1);
  cv::Mat noise(img.size(), CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(20));
  img += noise;
  return Frame{img, n, at};
}

Frame black_frame(std::uint64_t n, milliseconds at) {
  cv::Mat img(48, 64, CV_8UC3, cv::Scalar::all(1));
  cv::RNG rng(n + 1);
  cv::Mat noise(img.size(), CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(4));
  img += noise;
  return Frame{img, n, at};
}

}  // namespace

TEST(CameraHealth, NoFrameYetScoresZero) {
  const CameraHealth health;
  const HealthReport r = health.report(milliseconds(100));
  EXPECT_EQ(r.score, 0.0);
  EXPECT_EQ(r.reason, "no frame yet");
}

TEST(CameraHealth, LiveCameraScoresOne) {
  CameraHealth health;
  for (std::uint64_t n = 0; n < 20; ++n) health.observe(live_frame(n, milliseconds(66 * n)));
  const HealthReport r = health.report(milliseconds(66 * 19 + 10));
  EXPECT_DOUBLE_EQ(r.score, 1.0);
  EXPECT_EQ(r.reason, "ok");
}

TEST(CameraHealth, BlackCameraScoresZero) {
  CameraHealth health;
  for (std::uint64_t n = 0; n < 20; ++n) health.observe(black_frame(n, milliseconds(66 * n)));
  const HealthReport r = health.report(milliseconds(66 * 19));
  EXPECT_EQ(r.score, 0.0);
  EXPECT_DOUBLE_EQ(r.black_fraction, 1.0);
  EXPECT_NE(r.reason.find("black"), std::string::npos);
}

TEST(CameraHealth, GoingBlackLowersTheScoreInProportionToTheWindow) {
  HealthOptions o;
  o.window = 10;
  CameraHealth health(o);
  for (std::uint64_t n = 0; n < 10; ++n) health.observe(live_frame(n, milliseconds(66 * n)));
  for (std::uint64_t n = 10; n < 13; ++n) health.observe(black_frame(n, milliseconds(66 * n)));
  EXPECT_NEAR(health.report(milliseconds(66 * 12)).score, 0.7, 1e-9);
}

TEST(CameraHealth, FrozenFramesGoStaleThenDead) {
  CameraHealth health;  // stale after 500 ms, dead after 2000 ms
  const Frame first = live_frame(0, milliseconds(0));
  health.observe(first);
  // The driver keeps handing out the same buffer.
  for (int n = 1; n <= 40; ++n) health.observe(Frame{first.image.clone(), static_cast<std::uint64_t>(n), milliseconds(66 * n)});
  EXPECT_DOUBLE_EQ(health.report(milliseconds(400)).score, 1.0);
  EXPECT_NEAR(health.report(milliseconds(1250)).score, 0.5, 1e-9);
  const HealthReport dead = health.report(milliseconds(66 * 40));
  EXPECT_EQ(dead.score, 0.0);
  EXPECT_NE(dead.reason.find("no new frame"), std::string::npos);
}

TEST(CameraHealth, StalledCameraIsDeadAfterTheDeadline) {
  CameraHealth health;
  health.observe(live_frame(0, milliseconds(0)));
  EXPECT_EQ(health.report(milliseconds(2000)).score, 0.0);
}

TEST(CameraHealth, UnreadableFramesLowerTheScore) {
  HealthOptions o;
  o.window = 4;
  CameraHealth health(o);
  health.observe(live_frame(0, milliseconds(0)));
  health.observe(live_frame(1, milliseconds(66)));
  health.observe_error(milliseconds(132));
  health.observe_error(milliseconds(198));
  const HealthReport r = health.report(milliseconds(200));
  EXPECT_NEAR(r.score, 0.5, 1e-9);
  EXPECT_NE(r.reason.find("unreadable"), std::string::npos);
}

TEST(CameraHealth, RecoversWhenLiveFramesReturn) {
  HealthOptions o;
  o.window = 5;
  CameraHealth health(o);
  for (std::uint64_t n = 0; n < 5; ++n) health.observe(black_frame(n, milliseconds(66 * n)));
  ASSERT_EQ(health.report(milliseconds(330)).score, 0.0);
  for (std::uint64_t n = 5; n < 10; ++n) health.observe(live_frame(n, milliseconds(66 * n)));
  EXPECT_DOUBLE_EQ(health.report(milliseconds(66 * 9)).score, 1.0);
}
