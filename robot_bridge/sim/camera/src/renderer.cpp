#include "cadre/camera_sim/renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace cadre::camera_sim {
namespace {

constexpr double kNearPlaneM = 0.3;
constexpr int kShift = 4;                       // fixed-point bits for sub-pixel drawing
constexpr double kScale = 1 << kShift;

// Corner-convention coordinates (intrinsics.hpp) to OpenCV's drawing coordinates, where (0, 0)
// is the centre of the top-left pixel, in fixed point.
cv::Point fixed(double u, double v) {
  return {static_cast<int>(std::lround((u - 0.5) * kScale)), static_cast<int>(std::lround((v - 0.5) * kScale))};
}

struct Projected {
  std::size_t index = 0;   // into the input span
  double depth = 0.0;      // Z
  double lateral = 0.0;    // X (right)
  double u = 0.0;          // centre column
  double v_bottom = 0.0;
  double v_top = 0.0;
  double w_px = 0.0;
  double full_area = 0.0;
  cv::Rect box;            // unclipped, integer cover of the shape
};

cv::Scalar muted_colour(cv::RNG& rng) {
  const double base = rng.uniform(60.0, 170.0);
  return {base + rng.uniform(-20.0, 20.0), base + rng.uniform(-20.0, 20.0), base + rng.uniform(-20.0, 20.0)};
}

void draw_background(cv::Mat& img, double horizon, cv::RNG& rng) {
  const int rows = img.rows;
  const int h = std::clamp(static_cast<int>(std::lround(horizon)), 0, rows);
  for (int r = 0; r < rows; ++r) {
    cv::Scalar c;
    if (r < h) {
      const double t = h > 1 ? static_cast<double>(r) / static_cast<double>(h - 1) : 1.0;
      c = cv::Scalar(235 - 15 * t, 200 + 15 * t, 165 + 40 * t);  // blue at the top, hazy at the horizon
    } else {
      const double t = rows - h > 1 ? static_cast<double>(r - h) / static_cast<double>(rows - h - 1) : 1.0;
      c = cv::Scalar(85 + 20 * t, 105 + 20 * t, 100 + 20 * t);   // grey-green ground, lighter near the robot
    }
    img.row(r).setTo(c);
  }
  if (h < rows) {
    // Low-frequency mottling of the ground: a coarse random field, upsampled.
    cv::Mat coarse(12, 16, CV_32FC1);
    rng.fill(coarse, cv::RNG::NORMAL, cv::Scalar::all(0.0), cv::Scalar::all(8.0));
    cv::Mat field;
    cv::resize(coarse, field, cv::Size(img.cols, rows - h), 0, 0, cv::INTER_CUBIC);
    cv::Mat ground = img.rowRange(h, rows);
    cv::Mat ground_f;
    ground.convertTo(ground_f, CV_32FC3);
    cv::Mat field3;
    cv::merge(std::array<cv::Mat, 3>{field, field, field}.data(), 3, field3);
    ground_f += field3;
    ground_f.convertTo(ground, CV_8UC3);
  }
}

void draw_clutter(cv::Mat& img, double horizon, int items, cv::RNG& rng) {
  const int top = std::clamp(static_cast<int>(horizon) + 2, 0, img.rows - 1);
  for (int i = 0; i < items; ++i) {
    const double u = rng.uniform(0.0, static_cast<double>(img.cols));
    const double v = rng.uniform(static_cast<double>(top), static_cast<double>(img.rows));
    // Nearer the bottom of the image is nearer the camera: bigger.
    const double scale = 0.3 + 1.4 * (v - top) / std::max(1.0, static_cast<double>(img.rows - top));
    const int kind = rng.uniform(0, 6);
    switch (kind) {
      case 0: {  // stone
        const double a = rng.uniform(3.0, 14.0) * scale;
        const double b = a * rng.uniform(0.4, 0.9);
        cv::ellipse(img, cv::RotatedRect(cv::Point2f(static_cast<float>(u), static_cast<float>(v)),
                                         cv::Size2f(static_cast<float>(2 * a), static_cast<float>(2 * b)),
                                         static_cast<float>(rng.uniform(0.0, 180.0))),
                    muted_colour(rng), cv::FILLED, cv::LINE_AA);
        break;
      }
      case 1: {  // litter: a muted rotated rectangle
        const cv::RotatedRect rr(cv::Point2f(static_cast<float>(u), static_cast<float>(v)),
                                 cv::Size2f(static_cast<float>(rng.uniform(4.0, 26.0) * scale),
                                            static_cast<float>(rng.uniform(3.0, 14.0) * scale)),
                                 static_cast<float>(rng.uniform(0.0, 180.0)));
        std::array<cv::Point2f, 4> pf;
        rr.points(pf.data());
        std::array<cv::Point, 4> pts;
        for (std::size_t k = 0; k < 4; ++k) pts[k] = cv::Point(cvRound(pf[k].x), cvRound(pf[k].y));
        cv::fillConvexPoly(img, pts.data(), 4, muted_colour(rng), cv::LINE_AA);
        break;
      }
      case 2: {  // orange speck: the target's colour, too small to matter
        cv::circle(img, cv::Point(cvRound(u), cvRound(v)), rng.uniform(1, 3), cv::Scalar(0, 110, 255), cv::FILLED,
                   cv::LINE_AA);
        break;
      }
      case 3: {  // stick
        const double len = rng.uniform(8.0, 40.0) * scale;
        const double ang = rng.uniform(0.0, std::numbers::pi);
        cv::line(img, cv::Point(cvRound(u), cvRound(v)),
                 cv::Point(cvRound(u + len * std::cos(ang)), cvRound(v + len * std::sin(ang))),
                 cv::Scalar(40, 55, 60), rng.uniform(1, 3), cv::LINE_AA);
        break;
      }
      case 4: {  // a saturated blob of another colour (blue, green, red, yellow)
        static const std::array<cv::Scalar, 4> kColours = {cv::Scalar(200, 60, 20), cv::Scalar(40, 170, 40),
                                                           cv::Scalar(40, 30, 200), cv::Scalar(20, 210, 230)};
        const double a = rng.uniform(3.0, 12.0) * scale;
        cv::ellipse(img, cv::RotatedRect(cv::Point2f(static_cast<float>(u), static_cast<float>(v)),
                                         cv::Size2f(static_cast<float>(2 * a), static_cast<float>(a)),
                                         static_cast<float>(rng.uniform(0.0, 180.0))),
                    kColours[static_cast<std::size_t>(rng.uniform(0, 4))], cv::FILLED, cv::LINE_AA);
        break;
      }
      default: {  // rust-coloured patch: the target's hue at a low saturation
        const double a = rng.uniform(4.0, 16.0) * scale;
        cv::ellipse(img, cv::RotatedRect(cv::Point2f(static_cast<float>(u), static_cast<float>(v)),
                                         cv::Size2f(static_cast<float>(2 * a), static_cast<float>(1.2 * a)),
                                         static_cast<float>(rng.uniform(0.0, 180.0))),
                    cv::Scalar(90, 110, 140), cv::FILLED, cv::LINE_AA);
        break;
      }
    }
  }
}

// Where a shape lands in a raster: raster column = (u - origin_u) * scale (corner convention).
struct Raster {
  double origin_u = 0.0;
  double origin_v = 0.0;
  double scale = 1.0;
  [[nodiscard]] cv::Point at(double u, double v) const {
    return fixed((u - origin_u) * scale, (v - origin_v) * scale);
  }
};

// Filled, not anti-aliased (OpenCV's LINE_AA polygons come out about 1.4 px too wide and too
// tall, measured: a bias the detector would inherit); anti-aliasing is done by supersampling.
void draw_shape(cv::Mat& img, Shape shape, const Projected& p, const Raster& r) {
  const double left = p.u - p.w_px / 2.0;
  const double right = p.u + p.w_px / 2.0;
  const cv::Scalar on(255);
  switch (shape) {
    case Shape::kBox:
    case Shape::kPost: {
      const std::array<cv::Point, 4> pts = {r.at(left, p.v_top), r.at(right, p.v_top), r.at(right, p.v_bottom),
                                            r.at(left, p.v_bottom)};
      cv::fillConvexPoly(img, pts.data(), 4, on, cv::LINE_8, kShift);
      break;
    }
    case Shape::kBall: {
      const double radius = (p.v_bottom - p.v_top) / 2.0;
      cv::circle(img, r.at(p.u, p.v_top + radius), static_cast<int>(std::lround(radius * r.scale * kScale)), on,
                 cv::FILLED, cv::LINE_8, kShift);
      break;
    }
    case Shape::kCone: {
      const std::array<cv::Point, 3> pts = {r.at(p.u, p.v_top), r.at(right, p.v_bottom), r.at(left, p.v_bottom)};
      cv::fillConvexPoly(img, pts.data(), 3, on, cv::LINE_8, kShift);
      break;
    }
  }
}

constexpr int kSupersample = 4;

// Paints one object: its coverage of each pixel comes from a 4x4 supersampled mask, so edges
// blend by the area the shape covers; a pixel at least half covered is labelled `label`.
void composite(cv::Mat& img, cv::Mat& labels, const WorldObject& o, const Projected& p, std::uint16_t label) {
  const cv::Rect roi = cv::Rect(p.box.x - 1, p.box.y - 1, p.box.width + 2, p.box.height + 2) &
                       cv::Rect(0, 0, img.cols, img.rows);
  if (roi.empty()) return;
  cv::Mat hi = cv::Mat::zeros(roi.height * kSupersample, roi.width * kSupersample, CV_8UC1);
  draw_shape(hi, o.shape, p, Raster{static_cast<double>(roi.x), static_cast<double>(roi.y), kSupersample});
  cv::Mat coverage;
  cv::resize(hi, coverage, roi.size(), 0, 0, cv::INTER_AREA);
  labels(roi).setTo(cv::Scalar(label), coverage >= 128);
  cv::Mat alpha;
  coverage.convertTo(alpha, CV_32FC1, 1.0 / 255.0);
  cv::Mat alpha3;
  cv::merge(std::array<cv::Mat, 3>{alpha, alpha, alpha}.data(), 3, alpha3);
  cv::Mat region;
  img(roi).convertTo(region, CV_32FC3);
  cv::Mat paint(roi.size(), CV_32FC3, o.bgr);
  region = region.mul(cv::Scalar::all(1.0) - alpha3) + paint.mul(alpha3);
  region.convertTo(img(roi), CV_8UC3);
}

}  // namespace

CameraRenderer::CameraRenderer(const camera::CameraIntrinsics& intrinsics, const CameraMount& mount)
    : intrinsics_(intrinsics), mount_(mount) {
  CADRE_EXPECTS(intrinsics_.validate().has_value());
  CADRE_EXPECTS(mount_.height_m > 0.0);
}

RenderedFrame CameraRenderer::render(const Pose2D& pose, std::span<const WorldObject> objects,
                                     const RenderOptions& options, std::uint64_t seed) const {
  const camera::CameraIntrinsics& k = intrinsics_;
  cv::RNG rng(seed == 0 ? 0x9E3779B97F4A7C15ULL : seed);  // cv::RNG treats 0 specially
  RenderedFrame out;
  cv::Mat img(k.height, k.width, CV_8UC3);

  if (options.blackout) {
    cv::Mat sensor(k.height, k.width, CV_32FC3);
    rng.fill(sensor, cv::RNG::NORMAL, cv::Scalar::all(2.0), cv::Scalar::all(1.5));
    sensor.convertTo(img, CV_8UC3);
    out.bgr = img;
    return out;
  }

  draw_background(img, k.cy, rng);
  draw_clutter(img, k.cy, options.clutter_items, rng);

  // Project every object in front of the camera.
  const double c = std::cos(pose.heading_rad);
  const double s = std::sin(pose.heading_rad);
  std::vector<Projected> projected;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const WorldObject& o = objects[i];
    const Eigen::Vector2d d = o.position - pose.position;
    const double forward = c * d.x() + s * d.y();
    const double left = -s * d.x() + c * d.y();
    if (forward < kNearPlaneM) continue;
    Projected p;
    p.index = i;
    p.depth = forward;
    p.lateral = -left;
    p.u = k.fx * p.lateral / p.depth + k.cx;
    p.v_bottom = k.cy + k.fy * mount_.height_m / p.depth;
    p.v_top = k.cy + k.fy * (mount_.height_m - o.height_m) / p.depth;
    p.w_px = k.fx * o.width_m / p.depth;
    const double h_px = p.v_bottom - p.v_top;
    switch (o.shape) {
      case Shape::kBox:
      case Shape::kPost: p.full_area = p.w_px * h_px; break;
      case Shape::kBall: p.full_area = std::numbers::pi * h_px * h_px / 4.0; break;
      case Shape::kCone: p.full_area = p.w_px * h_px / 2.0; break;
    }
    const double half_w = o.shape == Shape::kBall ? h_px / 2.0 : p.w_px / 2.0;
    const int x0 = static_cast<int>(std::floor(p.u - half_w));
    const int x1 = static_cast<int>(std::ceil(p.u + half_w));
    const int y0 = static_cast<int>(std::floor(p.v_top));
    const int y1 = static_cast<int>(std::ceil(p.v_bottom));
    p.box = cv::Rect(x0, y0, std::max(1, x1 - x0), std::max(1, y1 - y0));
    if ((p.box & cv::Rect(0, 0, k.width, k.height)).empty()) continue;
    projected.push_back(p);
  }
  // Far to near; ties in a fixed order.
  std::ranges::sort(projected, [](const Projected& a, const Projected& b) {
    return a.depth != b.depth ? a.depth > b.depth : a.index < b.index;
  });

  cv::Mat labels = cv::Mat::zeros(k.height, k.width, CV_16UC1);
  for (std::size_t n = 0; n < projected.size(); ++n) {
    const Projected& p = projected[n];
    const WorldObject& o = objects[p.index];
    // A soft dark shadow where the object meets the ground.
    const double shadow_w = std::max(1.0, p.w_px * 0.6);
    cv::ellipse(img, fixed(p.u, p.v_bottom), cv::Size(static_cast<int>(shadow_w * kScale),
                                                      static_cast<int>(std::max(1.0, shadow_w * 0.12) * kScale)),
                0.0, 0.0, 360.0, cv::Scalar(55, 65, 65), cv::FILLED, cv::LINE_AA, kShift);
    composite(img, labels, o, p, static_cast<std::uint16_t>(n + 1));
  }

  // Visible pixels and their bounding box, per object.
  std::vector<int> count(projected.size() + 1, 0);
  std::vector<cv::Rect> visible(projected.size() + 1);
  for (int r = 0; r < labels.rows; ++r) {
    const auto* row = labels.ptr<std::uint16_t>(r);
    for (int col = 0; col < labels.cols; ++col) {
      const std::size_t l = row[col];
      if (l == 0) continue;
      ++count[l];
      visible[l] |= cv::Rect(col, r, 1, 1);
    }
  }
  for (std::size_t n = 0; n < projected.size(); ++n) {
    const Projected& p = projected[n];
    const WorldObject& o = objects[p.index];
    RenderedObject ro;
    ro.id = o.id;
    ro.suspicious = o.suspicious;
    ro.projected_box = p.box & cv::Rect(0, 0, k.width, k.height);
    ro.visible_box = visible[n + 1];
    ro.full_area_px = p.full_area;
    ro.visible_fraction = p.full_area > 0.0 ? std::min(1.0, count[n + 1] / p.full_area) : 0.0;
    ro.bearing_rad = std::atan2(-p.lateral, p.depth);
    ro.depth_m = p.depth;
    ro.range_m = std::hypot(p.lateral, p.depth);
    out.objects.push_back(ro);
  }
  std::ranges::sort(out.objects, [](const RenderedObject& a, const RenderedObject& b) { return a.id < b.id; });

  // Lighting, blur and sensor noise.
  cv::Mat lit;
  img.convertTo(lit, CV_32FC3);
  cv::Mat column_gain(1, k.width, CV_32FC3);
  for (int col = 0; col < k.width; ++col) {
    const double g = options.gain * (1.0 + options.gradient * ((col + 0.5) / k.width - 0.5));
    column_gain.at<cv::Vec3f>(0, col) = cv::Vec3f(static_cast<float>(g * options.cast[0]),
                                                  static_cast<float>(g * options.cast[1]),
                                                  static_cast<float>(g * options.cast[2]));
  }
  for (int r = 0; r < lit.rows; ++r) {
    cv::Mat row = lit.row(r);
    cv::multiply(row, column_gain, row);
  }
  if (options.blur_sigma > 0.0) cv::GaussianBlur(lit, lit, cv::Size(0, 0), options.blur_sigma);
  if (options.noise_stddev > 0.0) {
    cv::Mat noise(lit.size(), CV_32FC3);
    rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0.0), cv::Scalar::all(options.noise_stddev));
    lit += noise;
  }
  lit.convertTo(out.bgr, CV_8UC3);
  return out;
}

}  // namespace cadre::camera_sim
