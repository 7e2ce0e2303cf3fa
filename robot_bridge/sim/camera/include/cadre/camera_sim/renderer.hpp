// CameraRenderer: synthetic camera frames for the simulator and the detector's tests.
//
//   CameraRenderer r(intrinsics, CameraMount{.height_m = 0.4});
//   std::vector<WorldObject> world = {{.position = {5.0, 1.0}, .shape = Shape::kBox, .suspicious = true}};
//   RenderedFrame f = r.render(Pose2D{{0, 0}, 0.0}, world, RenderOptions{}, /*seed=*/7);
//   f.bgr (CV_8UC3), f.objects (ground truth: box, visible fraction, bearing, range per object)
//
// Scene model (simple on purpose): a flat ground plane z = 0 and a sky above the horizon; the
// camera sits height_m above the robot's origin, looking along the robot's heading with no pitch
// or roll, so the horizon is row cy. Every object is a flat upright shape standing on the ground
// at `position` and facing the camera, parallel to the image plane (a billboard): a box shows
// its width_m x height_m side as a rectangle, a ball a disc of diameter height_m, a cone a
// triangle, a post a rectangle. Pinhole projection with the shared CameraIntrinsics (corner
// pixel convention, see intrinsics.hpp); objects closer than 0.3 m ahead are not drawn. Objects
// are painted far to near, so near ones occlude far ones, and a label image gives each
// object's visible fraction. Then, seeded by `seed`: clutter on the ground (stones, litter,
// orange specks, lines), a lighting gain with a colour cast and a left-right gradient, optional
// blur, Gaussian sensor noise. Blackout replaces the frame by a lens-capped sensor (near-black
// noise) and reports no object.
// Deterministic: the same inputs and seed give the same pixels (cv::RNG, no global state).
// Cost: O(pixels + objects * their pixels). Thread-safety: render() is const.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "cadre/camera/intrinsics.hpp"

namespace cadre::camera_sim {

enum class Shape { kBox, kBall, kCone, kPost };

struct WorldObject {
  int id = 0;
  Eigen::Vector2d position{0.0, 0.0};   // world frame, m: where the object stands
  double width_m = 0.30;
  double height_m = 0.20;
  Shape shape = Shape::kBox;
  cv::Scalar bgr{0, 110, 255};          // orange, the detector's default target colour
  bool suspicious = false;              // ground truth: an IED-like object
};

struct Pose2D {
  Eigen::Vector2d position{0.0, 0.0};   // world frame, m
  double heading_rad = 0.0;             // counter-clockwise from the world x axis
};

struct CameraMount {
  double height_m = 0.40;               // optical centre above the ground
};

struct RenderOptions {
  double noise_stddev = 3.0;            // Gaussian sensor noise, grey levels per channel
  double gain = 1.0;                    // global brightness
  cv::Scalar cast{1.0, 1.0, 1.0};       // per-channel gains (B, G, R) on top of gain
  double gradient = 0.0;                // brightness goes from (1 - g/2) at the left to (1 + g/2) at the right
  double blur_sigma = 0.0;              // 0: no blur
  int clutter_items = 0;                // items scattered on the ground
  bool blackout = false;                // fault knob: lens cap / dead sensor
};

struct RenderedObject {
  int id = 0;
  bool suspicious = false;
  cv::Rect projected_box;               // whole projection clipped to the image
  cv::Rect visible_box;                 // bounding box of the pixels not occluded (empty if none)
  double visible_fraction = 0.0;        // visible pixels / pixels of the whole (unclipped) shape
  double full_area_px = 0.0;
  double bearing_rad = 0.0;             // positive left
  double depth_m = 0.0;                 // along the optical axis
  double range_m = 0.0;                 // ground distance from the camera
};

struct RenderedFrame {
  cv::Mat bgr;                          // CV_8UC3
  std::vector<RenderedObject> objects;  // objects in front of the camera whose shape meets the image
};

class CameraRenderer {
 public:
  CameraRenderer(const camera::CameraIntrinsics& intrinsics, const CameraMount& mount);

  [[nodiscard]] RenderedFrame render(const Pose2D& pose, std::span<const WorldObject> objects,
                                     const RenderOptions& options, std::uint64_t seed) const;

  [[nodiscard]] const camera::CameraIntrinsics& intrinsics() const noexcept { return intrinsics_; }
  [[nodiscard]] const CameraMount& mount() const noexcept { return mount_; }

 private:
  camera::CameraIntrinsics intrinsics_;
  CameraMount mount_;
};

}  // namespace cadre::camera_sim
