#include "cadre/camera/detector.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include <opencv2/imgproc.hpp>

#include "opencv_error.hpp"

namespace cadre::camera {
namespace {

double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

std::vector<Detection> run_pipeline(const cv::Mat& bgr, const CameraIntrinsics& k, const DetectorOptions& o) {
  cv::Mat blurred;
  cv::GaussianBlur(bgr, blurred, cv::Size(3, 3), 0.0);
  cv::Mat hsv;
  cv::cvtColor(blurred, hsv, cv::COLOR_BGR2HSV);
  cv::Mat mask;
  const TargetSpec& t = o.target;
  cv::inRange(hsv, cv::Scalar(t.hue_min, t.saturation_min, t.value_min), cv::Scalar(t.hue_max, 255, 255), mask);
  static const cv::Mat kOpen = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  static const cv::Mat kClose = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5));
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, kOpen);
  cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, kClose);

  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);

  const double expected_aspect = t.width_m / t.height_m;
  const double log_tol = std::log(o.aspect_tolerance);
  std::vector<Detection> out;
  for (const auto& contour : contours) {
    const double area = cv::contourArea(contour);
    if (area < o.min_area_px) continue;
    const cv::RotatedRect rotated = cv::minAreaRect(contour);
    const double rotated_area = static_cast<double>(rotated.size.area());
    if (rotated_area <= 0.0) continue;
    const double rectangularity = area / rotated_area;
    if (rectangularity < o.min_rectangularity) continue;

    const cv::Rect box = cv::boundingRect(contour);
    const bool cut_left_right = box.x <= 0 || box.x + box.width >= bgr.cols;
    const bool cut_top_bottom = box.y <= 0 || box.y + box.height >= bgr.rows;
    const double w = static_cast<double>(box.width);
    const double h = static_cast<double>(box.height);
    const double aspect = w / h;
    const double log_ratio = std::log(aspect / expected_aspect);
    // A border cuts one dimension short, so the aspect may only err in that direction.
    double aspect_error = std::abs(log_ratio);
    if (cut_left_right && log_ratio < 0.0) aspect_error = 0.0;
    if (cut_top_bottom && log_ratio > 0.0) aspect_error = 0.0;
    if (cut_left_right && cut_top_bottom) continue;  // a corner: neither dimension is whole
    if (aspect_error > log_tol) continue;

    Detection d;
    d.box = box;
    d.truncated = cut_left_right || cut_top_bottom;
    const double z_from_h = k.depth_from_height(t.height_m, h);
    const double z_from_w = k.depth_from_width(t.width_m, w);
    if (cut_left_right) {
      d.depth_m = z_from_h;
    } else if (cut_top_bottom) {
      d.depth_m = z_from_w;
    } else {
      d.depth_m = 0.5 * (z_from_h + z_from_w);
    }
    d.bearing_rad = k.bearing_of(static_cast<double>(box.x) + w / 2.0);
    d.range_m = d.depth_m / std::cos(d.bearing_rad);

    const double rect_score = clamp01((rectangularity - o.min_rectangularity) / (1.0 - o.min_rectangularity));
    const double aspect_score = clamp01(1.0 - aspect_error / log_tol);
    const double size_score = clamp01(area / (4.0 * o.min_area_px));
    d.confidence = clamp01(0.4 * rect_score + 0.4 * aspect_score + 0.2 * size_score) * (d.truncated ? 0.7 : 1.0);
    if (d.confidence < o.min_confidence) continue;
    out.push_back(d);
  }
  std::ranges::sort(out, [](const Detection& a, const Detection& b) {
    return std::tuple(-a.confidence, a.box.x, a.box.y) < std::tuple(-b.confidence, b.box.x, b.box.y);
  });
  return out;
}

}  // namespace

Result<SuspiciousObjectDetector> SuspiciousObjectDetector::create(const CameraIntrinsics& intrinsics,
                                                                  const DetectorOptions& options) {
  if (auto ok = intrinsics.validate(); !ok) return std::unexpected(ok.error());
  const TargetSpec& t = options.target;
  if (!(t.width_m > 0.0) || !(t.height_m > 0.0)) {
    return fail(ErrorCode::kInvalidInput, "target size {} x {} m must be positive", t.width_m, t.height_m);
  }
  if (t.hue_min < 0 || t.hue_max > 180 || t.hue_min > t.hue_max) {
    return fail(ErrorCode::kInvalidInput, "hue window [{}, {}] must lie in [0, 180]", t.hue_min, t.hue_max);
  }
  if (t.saturation_min < 0 || t.saturation_min > 255 || t.value_min < 0 || t.value_min > 255) {
    return fail(ErrorCode::kInvalidInput, "saturation_min {} and value_min {} must lie in [0, 255]",
                t.saturation_min, t.value_min);
  }
  if (!(options.min_area_px > 0.0) || !(options.min_rectangularity > 0.0 && options.min_rectangularity < 1.0) ||
      !(options.aspect_tolerance > 1.0)) {
    return fail(ErrorCode::kInvalidInput,
                "need min_area_px > 0 (got {}), min_rectangularity in (0, 1) (got {}), aspect_tolerance > 1 (got {})",
                options.min_area_px, options.min_rectangularity, options.aspect_tolerance);
  }
  return SuspiciousObjectDetector(intrinsics, options);
}

Result<std::vector<Detection>> SuspiciousObjectDetector::detect(const cv::Mat& bgr) const {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    return fail(ErrorCode::kInvalidInput, "detector needs an 8-bit BGR image (got type {}, {} pixels)", bgr.type(),
                bgr.total());
  }
  if (bgr.cols != intrinsics_.width || bgr.rows != intrinsics_.height) {
    return fail(ErrorCode::kInvalidInput, "frame is {}x{} but the intrinsics are for {}x{}", bgr.cols, bgr.rows,
                intrinsics_.width, intrinsics_.height);
  }
  return detail::opencv_call("detecting suspicious objects", [&] { return run_pipeline(bgr, intrinsics_, options_); });
}

}  // namespace cadre::camera
