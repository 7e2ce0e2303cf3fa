// The camera renderer (determinism, projection, occlusion, blackout) and SimCamera's fault
// knobs as seen by CameraHealth.
#include <chrono>
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "cadre/camera/health.hpp"
#include "cadre/camera_sim/renderer.hpp"
#include "cadre/camera_sim/sim_camera.hpp"

using namespace cadre::camera;
using namespace cadre::camera_sim;

namespace {

CameraIntrinsics camera() { return *CameraIntrinsics::from_hfov(640, 480, deg_to_rad(60.0)); }

WorldObject box_at(int id, double x, double y) {
  return WorldObject{.id = id, .position = {x, y}, .suspicious = true};
}

}  // namespace

TEST(CameraRenderer, SameSeedSamePixelsOtherSeedOtherPixels) {
  const CameraRenderer r(camera(), CameraMount{});
  RenderOptions o;
  o.clutter_items = 20;
  const std::vector<WorldObject> world = {box_at(1, 4.0, 0.0)};
  const RenderedFrame a = r.render({}, world, o, 11);
  const RenderedFrame b = r.render({}, world, o, 11);
  const RenderedFrame c = r.render({}, world, o, 12);
  EXPECT_EQ(cv::norm(a.bgr, b.bgr, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.bgr, c.bgr, cv::NORM_L1), 0.0);
}

TEST(CameraRenderer, ProjectsAnObjectAheadOntoTheImageCentreWithPinholeSize) {
  const CameraIntrinsics k = camera();
  const CameraRenderer r(k, CameraMount{.height_m = 0.4});
  const RenderedFrame f = r.render({}, std::vector<WorldObject>{box_at(1, 5.0, 0.0)}, RenderOptions{}, 1);
  ASSERT_EQ(f.objects.size(), 1U);
  const RenderedObject& o = f.objects[0];
  EXPECT_NEAR(o.bearing_rad, 0.0, 1e-12);
  EXPECT_NEAR(o.range_m, 5.0, 1e-12);
  EXPECT_NEAR(o.projected_box.x + o.projected_box.width / 2.0, k.cx, 1.0);
  EXPECT_NEAR(o.projected_box.height, k.fy * 0.20 / 5.0, 1.5);
  EXPECT_NEAR(o.projected_box.y + o.projected_box.height, k.cy + k.fy * 0.4 / 5.0, 1.0);  // on the ground
  EXPECT_GT(o.visible_fraction, 0.9);
}

TEST(CameraRenderer, NearObjectsOccludeFarOnes) {
  const CameraRenderer r(camera(), CameraMount{});
  // The camera looks down on objects shorter than its mount, so a far object shows above a near
  // one of the same size; a near object taller than the camera hides it.
  WorldObject wall = box_at(2, 3.0, 0.0);
  wall.width_m = 1.0;
  wall.height_m = 0.6;
  const std::vector<WorldObject> world = {box_at(1, 8.0, 0.0), wall};
  const RenderedFrame f = r.render({}, world, RenderOptions{}, 1);
  ASSERT_EQ(f.objects.size(), 2U);
  EXPECT_LT(f.objects[0].visible_fraction, 0.1);  // id 1, far, behind id 2
  EXPECT_GT(f.objects[1].visible_fraction, 0.9);
}

TEST(CameraRenderer, ObjectsBehindTheRobotAreNotSeen) {
  const CameraRenderer r(camera(), CameraMount{});
  const RenderedFrame f = r.render({}, std::vector<WorldObject>{box_at(1, -4.0, 0.0)}, RenderOptions{}, 1);
  EXPECT_TRUE(f.objects.empty());
}

TEST(CameraRenderer, BlackoutIsANearBlackFrameWithNoObjects) {
  const CameraRenderer r(camera(), CameraMount{});
  RenderOptions o;
  o.blackout = true;
  const RenderedFrame f = r.render({}, std::vector<WorldObject>{box_at(1, 4.0, 0.0)}, o, 1);
  EXPECT_TRUE(f.objects.empty());
  EXPECT_LT(cv::mean(f.bgr)[0], 5.0);
}

TEST(SimCamera, FaultKnobsShowInTheHealthScore) {
  SimCamera cam(CameraRenderer(camera(), CameraMount{}), 3);
  cam.set_scene({}, {box_at(1, 4.0, 0.0)});
  std::chrono::milliseconds now{0};
  auto source = cam.make_source([&now] { return std::chrono::nanoseconds(now); });
  CameraHealth health;
  auto step = [&] {
    now += std::chrono::milliseconds(100);
    auto frame = source->next();
    if (frame && frame->has_value()) {
      health.observe(**frame);
    } else {
      health.observe_error(now);
    }
    return health.report(now).score;
  };
  for (int i = 0; i < 20; ++i) step();
  EXPECT_DOUBLE_EQ(step(), 1.0);

  cam.set_blackout(true);
  for (int i = 0; i < 20; ++i) step();
  EXPECT_EQ(step(), 0.0);

  cam.set_blackout(false);
  for (int i = 0; i < 20; ++i) step();
  EXPECT_DOUBLE_EQ(step(), 1.0);

  cam.set_frozen(true);
  for (int i = 0; i < 25; ++i) step();  // 2.5 s of the same frame
  EXPECT_EQ(step(), 0.0);

  cam.set_frozen(false);
  cam.set_failing(true);
  for (int i = 0; i < 20; ++i) step();
  EXPECT_EQ(step(), 0.0);
}
