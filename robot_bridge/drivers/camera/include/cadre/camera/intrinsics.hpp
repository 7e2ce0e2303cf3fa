// CameraIntrinsics: the pinhole model the detector and the simulator's renderer share.
//
//   auto k = CameraIntrinsics::from_hfov(640, 480, deg_to_rad(60.0));   // square pixels
//   double b = k->bearing_of(u);            // rad, positive to the left (REP-103)
//   double z = k->depth_from_height(0.20, 37.0);   // m along the optical axis
//
// Model: an undistorted pinhole camera with square or rectangular pixels. A point (X right,
// Y down, Z forward) in the camera frame images at u = fx X/Z + cx, v = fy Y/Z + cy (pixels,
// origin at the top-left pixel's corner). The camera looks horizontally (no pitch), so the
// horizon is the row v = cy. Lens distortion is not modelled: undistort upstream
// (cv::undistort with calibrated coefficients) before a real lens reaches the detector.
// Preconditions: validate() passes (positive size and focal lengths). Thread-safety: plain values.
#pragma once

#include <numbers>

#include "cadre/common/error.hpp"

namespace cadre::camera {

[[nodiscard]] constexpr double deg_to_rad(double deg) noexcept { return deg * std::numbers::pi / 180.0; }
[[nodiscard]] constexpr double rad_to_deg(double rad) noexcept { return rad * 180.0 / std::numbers::pi; }

struct CameraIntrinsics {
  int width = 640;    // pixels
  int height = 480;   // pixels
  double fx = 554.3;  // focal length in pixels (horizontal)
  double fy = 554.3;  // focal length in pixels (vertical)
  double cx = 320.0;  // principal point, pixels
  double cy = 240.0;

  // Square pixels, principal point at the image centre; hfov in (0, pi).
  [[nodiscard]] static Result<CameraIntrinsics> from_hfov(int width, int height, double hfov_rad);

  [[nodiscard]] Result<void> validate() const;

  // Full horizontal field of view, rad.
  [[nodiscard]] double hfov() const;
  // Bearing of the ray through column u: atan((cx - u) / fx); positive left of the optical axis.
  [[nodiscard]] double bearing_of(double u) const;
  // Column of a ray at bearing b (inverse of bearing_of).
  [[nodiscard]] double column_of(double bearing_rad) const;
  // Depth Z (m, along the optical axis) of an upright object of real height h_m that spans
  // h_px rows; h_px > 0.
  [[nodiscard]] double depth_from_height(double h_m, double h_px) const { return fy * h_m / h_px; }
  [[nodiscard]] double depth_from_width(double w_m, double w_px) const { return fx * w_m / w_px; }
};

}  // namespace cadre::camera
