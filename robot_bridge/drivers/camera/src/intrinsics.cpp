#include "cadre/camera/intrinsics.hpp"

#include <cmath>

namespace cadre::camera {

Result<CameraIntrinsics> CameraIntrinsics::from_hfov(int width, int height, double hfov_rad) {
  if (!(hfov_rad > 0.0 && hfov_rad < std::numbers::pi)) {
    return fail(ErrorCode::kInvalidInput, "horizontal field of view {} rad is not in (0, pi)", hfov_rad);
  }
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = static_cast<double>(width) / 2.0 / std::tan(hfov_rad / 2.0);
  k.fy = k.fx;
  k.cx = static_cast<double>(width) / 2.0;
  k.cy = static_cast<double>(height) / 2.0;
  if (auto ok = k.validate(); !ok) return std::unexpected(ok.error());
  return k;
}

Result<void> CameraIntrinsics::validate() const {
  if (width <= 0 || height <= 0) {
    return fail(ErrorCode::kInvalidInput, "image size {}x{} must be positive", width, height);
  }
  if (!(fx > 0.0) || !(fy > 0.0) || !std::isfinite(fx) || !std::isfinite(fy)) {
    return fail(ErrorCode::kInvalidInput, "focal lengths fx={} fy={} must be positive and finite", fx, fy);
  }
  if (!std::isfinite(cx) || !std::isfinite(cy)) {
    return fail(ErrorCode::kInvalidInput, "principal point ({}, {}) must be finite", cx, cy);
  }
  return {};
}

double CameraIntrinsics::hfov() const {
  // Both edges of the image, each measured from the principal point.
  return std::atan(cx / fx) + std::atan((static_cast<double>(width) - cx) / fx);
}

double CameraIntrinsics::bearing_of(double u) const { return std::atan((cx - u) / fx); }

double CameraIntrinsics::column_of(double bearing_rad) const { return cx - fx * std::tan(bearing_rad); }

}  // namespace cadre::camera
