// SuspiciousObjectDetector: finds IED-like objects in a BGR frame by colour and shape, and says
// where they are (bearing, range) from the camera intrinsics and the object's known size.
//
//   auto det = SuspiciousObjectDetector::create(intrinsics, DetectorOptions{});
//   auto found = det->detect(frame.image);     // Result<std::vector<Detection>>
//   for (const Detection& d : *found) report(d.bearing_rad, d.range_m, d.confidence);
//
// The target (a lab stand-in for an IED, since real explosives cannot be used) is an upright
// box whose camera-facing side is a width_m x height_m rectangle of a saturated orange. The
// pipeline, per frame:
//   1. 3x3 Gaussian blur, BGR -> HSV, threshold the target's HSV window (a binary mask);
//      morphological opening (drops specks) then closing (fills holes that noise punches);
//   2. connected blobs of at least min_area_px; a blob is a target when it fills its bounding
//      box (>= min_rectangularity), its rows and columns end on the box's sides (>=
//      min_straightness), its aspect is within aspect_tolerance of width_m / height_m, and its
//      bottom edge sits where the ground is for an object of that size (ground_tolerance, if
//      camera_height_m > 0). Orange balls and cones fail the first two, posts the aspect,
//      other colours never enter the mask. A blob that fails is split where its outline jumps
//      (by columns, then by rows, two levels deep) and the pieces are tried again: a target
//      touching a post or a ball in the image is still found.
//   3. width and height to a fraction of a pixel from the R - B contrast profile across each
//      edge (linear in pixel coverage, so blur does not bias it); bearing = atan((cx - u) / fx)
//      at the box's centre column (positive left, REP-103); depth Z = mean of fy * height_m / h
//      and fx * width_m / w (pinhole, face parallel to the image plane); range = Z / cos(bearing),
//      the ground distance from the camera. A box that touches the image border is `truncated`:
//      its range uses only the dimension the border does not cut, its bearing is biased towards
//      the image centre and its confidence is scaled by 0.7.
// Confidence in [0, 1] mixes how rectangular and straight-sided, how close to the expected
// aspect and how large (relative to min_area_px) the blob is; below min_confidence it is dropped.
// Output order: by confidence, then left to right (deterministic). Cost: O(pixels) plus the
// blobs' pixels; a few ms at 640x480 on one core (README). Thread-safety: detect() is const and
// keeps no state, so one detector may serve several threads.
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "cadre/camera/intrinsics.hpp"
#include "cadre/common/error.hpp"

namespace cadre::camera {

struct TargetSpec {
  double width_m = 0.30;   // real size of the camera-facing side
  double height_m = 0.20;
  // HSV window in OpenCV units: H in [0, 180), S and V in [0, 255].
  int hue_min = 6;
  int hue_max = 20;
  int saturation_min = 120;
  int value_min = 70;
};

struct DetectorOptions {
  TargetSpec target;
  double min_area_px = 60.0;          // about 10 m away for the default target and camera
  double min_rectangularity = 0.86;   // blob pixels / bounding-box pixels
  double min_straightness = 0.85;     // share of rows (columns) ending within 1 px of the box's sides
  double aspect_tolerance = 1.3;      // w/h within [expected / tol, expected * tol]
  double camera_height_m = 0.40;      // optical centre above the ground; 0 turns the ground test off
  double ground_tolerance = 1.35;     // size depth / ground-contact depth within [1 / tol, tol]
  double min_confidence = 0.30;
};

struct Detection {
  cv::Rect box;               // image pixels
  double confidence = 0.0;    // [0, 1]
  double bearing_rad = 0.0;   // positive left of the optical axis
  double depth_m = 0.0;       // along the optical axis
  double range_m = 0.0;       // ground distance from the camera
  bool truncated = false;     // touches the image border
};

class SuspiciousObjectDetector {
 public:
  [[nodiscard]] static Result<SuspiciousObjectDetector> create(const CameraIntrinsics& intrinsics,
                                                               const DetectorOptions& options = {});

  // `bgr` is CV_8UC3 of the intrinsics' size (kInvalidInput otherwise).
  [[nodiscard]] Result<std::vector<Detection>> detect(const cv::Mat& bgr) const;

  [[nodiscard]] const CameraIntrinsics& intrinsics() const noexcept { return intrinsics_; }
  [[nodiscard]] const DetectorOptions& options() const noexcept { return options_; }

 private:
  SuspiciousObjectDetector(const CameraIntrinsics& intrinsics, const DetectorOptions& options)
      : intrinsics_(intrinsics), options_(options) {}
  CameraIntrinsics intrinsics_;
  DetectorOptions options_;
};

}  // namespace cadre::camera
