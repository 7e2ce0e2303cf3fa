#include "cadre/camera_sim/scenario.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <opencv2/core.hpp>

namespace cadre::camera_sim {
namespace {

double iou(const cv::Rect& a, const cv::Rect& b) {
  const double inter = static_cast<double>((a & b).area());
  const double uni = static_cast<double>(a.area()) + static_cast<double>(b.area()) - inter;
  return uni > 0.0 ? inter / uni : 0.0;
}

}  // namespace

Scenario make_scenario(std::uint64_t seed, const ScenarioOptions& o) {
  cv::RNG rng(seed * 0x9E3779B97F4A7C15ULL + 1);
  Scenario s;
  s.pose.position = {rng.uniform(-20.0, 20.0), rng.uniform(-20.0, 20.0)};
  s.pose.heading_rad = rng.uniform(-std::numbers::pi, std::numbers::pi);

  const double half = o.hfov_rad / 2.0 + o.bearing_margin_rad;
  std::vector<Eigen::Vector2d> placed;  // robot frame (forward, left)
  // Objects stand at least 0.6 m apart, as separate things on the ground do.
  auto place = [&]() {
    Eigen::Vector2d p;
    for (int attempt = 0; attempt < 20; ++attempt) {
      const double range = rng.uniform(o.min_range_m, o.max_range_m);
      const double bearing = rng.uniform(-half, half);
      p = {range * std::cos(bearing), range * std::sin(bearing)};
      const bool clear = std::ranges::none_of(placed, [&](const Eigen::Vector2d& q) { return (p - q).norm() < 0.6; });
      if (clear) break;
    }
    placed.push_back(p);
    const double c = std::cos(s.pose.heading_rad);
    const double sn = std::sin(s.pose.heading_rad);
    return Eigen::Vector2d(s.pose.position.x() + c * p.x() - sn * p.y(), s.pose.position.y() + sn * p.x() + c * p.y());
  };

  int next_id = 1;
  const int suspicious = rng.uniform(0.0, 1.0) < o.p_empty ? 0 : rng.uniform(1, o.max_suspicious + 1);
  for (int i = 0; i < suspicious; ++i) {
    WorldObject w;
    w.id = next_id++;
    w.position = place();
    w.shape = Shape::kBox;
    w.width_m = 0.30;
    w.height_m = 0.20;
    w.bgr = cv::Scalar(rng.uniform(0.0, 30.0), rng.uniform(90.0, 130.0), rng.uniform(225.0, 255.0));
    w.suspicious = true;
    s.objects.push_back(w);
  }
  const int inert = rng.uniform(0, o.max_inert + 1);
  static const std::array<cv::Scalar, 5> kOtherColours = {cv::Scalar(200, 80, 30), cv::Scalar(50, 160, 50),
                                                          cv::Scalar(130, 130, 130), cv::Scalar(20, 210, 235),
                                                          cv::Scalar(40, 30, 200)};
  for (int i = 0; i < inert; ++i) {
    WorldObject w;
    w.id = next_id++;
    w.position = place();
    const cv::Scalar orange(rng.uniform(0.0, 30.0), rng.uniform(90.0, 130.0), rng.uniform(225.0, 255.0));
    switch (rng.uniform(0, 4)) {
      case 0:  // a ball of the target's colour
        w.shape = Shape::kBall;
        w.width_m = w.height_m = 0.25;
        w.bgr = orange;
        break;
      case 1:  // a traffic cone
        w.shape = Shape::kCone;
        w.width_m = 0.30;
        w.height_m = 0.45;
        w.bgr = orange;
        break;
      case 2:  // a marker post
        w.shape = Shape::kPost;
        w.width_m = 0.08;
        w.height_m = 0.60;
        w.bgr = orange;
        break;
      default:  // a box of another colour
        w.shape = Shape::kBox;
        w.width_m = rng.uniform(0.2, 0.5);
        w.height_m = rng.uniform(0.15, 0.4);
        w.bgr = kOtherColours[static_cast<std::size_t>(rng.uniform(0, 5))];
        break;
    }
    s.objects.push_back(w);
  }

  RenderOptions& r = s.render;
  r.noise_stddev = rng.uniform(o.noise_min, o.noise_max);
  r.gain = rng.uniform(o.gain_min, o.gain_max);
  r.cast = cv::Scalar(rng.uniform(1.0 - o.cast_spread, 1.0 + o.cast_spread),
                      rng.uniform(1.0 - o.cast_spread, 1.0 + o.cast_spread),
                      rng.uniform(1.0 - o.cast_spread, 1.0 + o.cast_spread));
  r.gradient = rng.uniform(-o.gradient_max, o.gradient_max);
  r.blur_sigma = rng.uniform(0.0, 1.0) < o.p_blur ? rng.uniform(0.5, 1.2) : 0.0;
  r.clutter_items = rng.uniform(0, o.max_clutter + 1);
  return s;
}

FrameScore score_frame(std::span<const camera::Detection> detections, std::span<const RenderedObject> truth,
                       const ScoringOptions& options) {
  struct Target {
    const RenderedObject* object;
    bool counted;
    bool taken = false;
  };
  std::vector<Target> targets;
  for (const RenderedObject& t : truth) {
    if (!t.suspicious || t.visible_box.empty()) continue;
    const double visible_area = t.visible_fraction * t.full_area_px;
    const bool counted = t.visible_fraction >= options.min_visible_fraction && visible_area >= options.min_area_px;
    targets.push_back({&t, counted});
  }
  FrameScore score;
  for (const camera::Detection& d : detections) {
    Target* best = nullptr;
    double best_iou = options.min_iou;
    for (Target& t : targets) {
      if (t.taken) continue;
      const double v = iou(d.box, t.object->visible_box);
      if (v >= best_iou) {
        best_iou = v;
        best = &t;
      }
    }
    if (best == nullptr) {
      ++score.false_positives;
      continue;
    }
    best->taken = true;
    if (!best->counted) {
      ++score.dont_care_hits;
      continue;
    }
    ++score.true_positives;
    score.matches.push_back({d.bearing_rad - best->object->bearing_rad,
                             (d.range_m - best->object->range_m) / best->object->range_m});
  }
  for (const Target& t : targets) {
    if (t.counted && !t.taken) ++score.false_negatives;
  }
  return score;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::ranges::sort(values);
  const double rank = std::ceil(std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(values.size()));
  const auto index = static_cast<std::size_t>(std::max(1.0, rank)) - 1;
  return values[std::min(index, values.size() - 1)];
}

}  // namespace cadre::camera_sim
